"""The vehicle and the track under the pantograph (seed 003): track irregularity profiles,
vertical vehicle models on a rail track, and the roof motion that drives the pantograph base."""
