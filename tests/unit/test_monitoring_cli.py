"""``pantocat monitor ...`` end to end (issue 15 item 6): each command's JSON keys, values that
recover the synthetic truth, ``--json`` equal to the file, the figures, and every bad input as
exit 2 with a one-line error naming the field and nothing written."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pantocat.cli import main
from pantocat.monitoring import synthetic as sy
from pantocat.monitoring.files import write_run_file
from pantocat.monitoring.runs import RunMetadata

DIAMETER = 0.92  # m
CORRUGATION = sy.Corrugation(wavelength_m=0.06, amplitude_m=10e-6, kp_from_m=1150.0,
                             kp_to_m=1250.0)
SHOCK_KP = 10500.0  # m
PEAKS = (15.0, 20.0, 25.0)  # m/s², one passage each: a growing shock
STRIPS_HZ = (72.0, 86.0)


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Small synthetic runs written as files: an axle box (16 s at 10 kHz, 30 m/s ±5 %, a
    0.5 mm flat, 100 m of 60 mm corrugation; rigid follower, as the apparent profile assumes)
    under the file's own column names in km/h and g, three pan-head passages (20 s at 1 kHz,
    200 km/h ±5 %), one longer pan-head run for the strip modes (60 s)."""
    base = tmp_path_factory.mktemp("monitor")
    aba = sy.axle_box_run(np.random.default_rng(8), duration_s=16.0, fs=10000.0,
                          flat_depth_m=0.5e-3, wheel_diameter_m=DIAMETER,
                          corrugations=[CORRUGATION], contact_resonance_hz=None,
                          metadata=RunMetadata(name="aba-0501", line="L1", asset="axle 1"))
    write_run_file(aba, base / "aba.parquet")
    # the same run in a vendor's naming and units
    import pyarrow as pa
    import pyarrow.parquet as pq
    pq.write_table(pa.table({"t_s": aba.time, "pk_m": aba.position, "v_kmh": aba.speed * 3.6,
                             "acc_g": aba.channel("axle_box_acceleration") / 9.81}),
                   base / "vendor.parquet")
    out = {"aba": base / "aba.parquet", "vendor": base / "vendor.parquet"}
    # 12 s at 20 kHz with the same flat and corrugation: the flat's impacts raise the
    # 300-1000 mm band in patches unless the wheel-periodic content is removed
    flat = sy.axle_box_run(np.random.default_rng(8), duration_s=12.0, fs=20000.0,
                           flat_depth_m=0.5e-3, wheel_diameter_m=DIAMETER,
                           corrugations=[CORRUGATION], contact_resonance_hz=None,
                           metadata=RunMetadata(name="aba-flat", asset="axle 1"))
    out["flat"] = write_run_file(flat, base / "flat.parquet")
    for p, peak in enumerate(PEAKS):
        run = sy.pan_head_run(np.random.default_rng(100 + p), duration_s=20.0, fs=1000.0,
                              shocks=[sy.Shock(SHOCK_KP, peak)],
                              strip_frequencies_hz=STRIPS_HZ)
        out[f"pass{p}"] = write_run_file(run, base / f"2026-05-0{p + 1}.csv")  # named by the stem
    strips = sy.pan_head_run(np.random.default_rng(7), duration_s=60.0, fs=1000.0,
                             strip_frequencies_hz=STRIPS_HZ)
    out["strips"] = write_run_file(strips, base / "strips.parquet")
    return out


def _no_name(path: Path) -> Path:
    """Drop the ``# name:`` header line so that the run is named by the file's stem."""
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(line for line in lines if not line.startswith("# name:")))
    return path


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, dict, str]:
    code = main([*args, "--json", "--quiet"])
    captured = capsys.readouterr()
    return code, (json.loads(captured.out) if code == 0 else {}), captured.err


def test_wheel_flats_command(files: dict[str, Path], tmp_path: Path,
                             capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "wheel"
    code, data, _ = _run(["monitor", "wheel-flats", str(files["vendor"]), "--columns",
                          "time=t_s,position=pk_m,speed=v_kmh,axle_box_acceleration=acc_g",
                          "--scale", "speed=0.2777777777777778,axle_box_acceleration=9.81",
                          "--window-s", "4", "-o", str(out)], capsys)
    assert code == 0
    assert data == json.loads((out / "wheel_flats.json").read_text())
    assert set(data) >= {"circumference_m", "diameter_m", "flat_detected", "severity",
                         "windows", "orders"}
    assert set(data["windows"][0]) == {"kp_from_m", "kp_to_m", "speed_mps", "peak_quefrency_m",
                                       "peak_value"}
    assert data["flat_detected"] is True
    # the fundamental πD (not a rahmonic), within 3 mm (0.1 %) with the speed varying ±5 %
    assert data["circumference_m"] == pytest.approx(math.pi * DIAMETER, abs=3e-3)
    assert data["diameter_m"] == pytest.approx(DIAMETER, abs=1e-3)
    assert len(data["windows"]) == 3 and sorted(data["orders"], key=int) == [
        str(k) for k in range(1, 31)]
    assert data["input"]["samples"] == 160_000
    assert (out / "cepstrum.png").read_bytes()[:4] == b"\x89PNG"
    # the text summary
    assert main(["monitor", "wheel-flats", str(files["aba"]), "--window-s", "4", "-o",
                 str(tmp_path / "text"), "-q"]) == 0
    printed = capsys.readouterr().out
    assert "flat detected: circumference 2.89" in printed and "written:" in printed


def test_corrugation_command(files: dict[str, Path], tmp_path: Path,
                             capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "corr"
    code, data, _ = _run(["monitor", "corrugation", str(files["aba"]), "--segment-m", "1",
                          "-o", str(out)], capsys)
    assert code == 0 and data == json.loads((out / "corrugation.json").read_text())
    assert data["bands_m"] == [[0.01, 0.03], [0.03, 0.1], [0.1, 0.3], [0.3, 1.0]]
    assert set(data) >= {"bands_m", "sections", "table"}
    corrugated = [s for s in data["sections"] if s["band_m"] == [0.03, 0.1]]
    assert len(corrugated) == 1
    (section,) = corrugated
    assert set(section) >= {"kp_from_m", "kp_to_m", "band_m", "rms", "unit"}
    # KP range within 2 m (the generator's 1 m tapers, 1 m segments), RMS A/√2 within 15 %
    assert section["kp_from_m"] == pytest.approx(CORRUGATION.kp_from_m, abs=2.0)
    assert section["kp_to_m"] == pytest.approx(CORRUGATION.kp_to_m, abs=2.0)
    assert section["rms"] == pytest.approx(CORRUGATION.amplitude_m / math.sqrt(2), rel=0.15)
    assert section["unit"] == "m"
    import pyarrow.parquet as pq
    table = pq.read_table(data["table"])
    assert table.num_rows > 400 and "rms_30_100mm" in table.column_names
    assert Path(data["table_csv"]).is_file() and (out / "band_rms.png").is_file()
    # the seed's octave bands as an option
    code, seed, _ = _run(["monitor", "corrugation", str(files["aba"]), "--bands", "seed",
                          "-o", str(tmp_path / "seed")], capsys)
    assert code == 0 and len(seed["bands_m"]) == 8


@pytest.mark.slow  # 3 s (the fast tier keeps test_corrugation_command)
def test_corrugation_command_removes_the_wheel_content(files: dict[str, Path], tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    # default auto: wheel-flats on the same run (12 s: shorter than one 13 s window, so its
    # 70 m windows) finds the flat, its circumference is removed: only the true section is left
    code, auto, _ = _run(["monitor", "corrugation", str(files["flat"]), "-o",
                          str(tmp_path / "auto")], capsys)
    assert code == 0
    assert auto["wheel_content_removed"] is True
    assert auto["wheel_circumference_m"] == pytest.approx(math.pi * DIAMETER, abs=3e-3)
    assert auto["wheel_content_reason"].startswith("auto: wheel-flats detected a flat")
    (section,) = auto["sections"]
    assert section["band_m"] == [0.03, 0.1]
    assert section["kp_from_m"] == pytest.approx(CORRUGATION.kp_from_m, abs=2.0)
    assert section["kp_to_m"] == pytest.approx(CORRUGATION.kp_to_m, abs=2.0)
    assert section["rms"] == pytest.approx(CORRUGATION.amplitude_m / math.sqrt(2), rel=0.15)
    # off: the flat's impacts come back as 300-1000 mm "corrugation"
    code, off, _ = _run(["monitor", "corrugation", str(files["flat"]), "--wheel-circumference",
                         "off", "-o", str(tmp_path / "off")], capsys)
    assert code == 0 and off["wheel_content_removed"] is False
    assert off["wheel_circumference_m"] is None
    spurious = [s for s in off["sections"] if s["band_m"] == [0.3, 1.0]]
    assert len(spurious) >= 4
    # a given circumference, and the text summary says what was removed
    code, given, _ = _run(["monitor", "corrugation", str(files["flat"]), "--wheel-circumference",
                           "2.8903", "--wheel-revolutions", "16", "-o", str(tmp_path / "given")],
                          capsys)
    assert code == 0 and given["wheel_circumference_m"] == 2.8903
    assert given["wheel_revolutions"] == 16 and len(given["sections"]) == 1
    assert main(["monitor", "corrugation", str(files["flat"]), "-o", str(tmp_path / "text"),
                 "-q"]) == 0
    assert "wheel content: auto: wheel-flats detected a flat" in capsys.readouterr().out


def test_shocks_command_over_passages(files: dict[str, Path], tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    paths = [_no_name(files[f"pass{p}"]) for p in range(3)]
    out = tmp_path / "shocks"
    code, data, _ = _run(["monitor", "shocks", *map(str, paths), "--thresholds", "10,20,30,40",
                          "-o", str(out)], capsys)
    assert code == 0 and data == json.loads((out / "shocks.json").read_text())
    assert set(data) >= {"shocks", "locations"}
    assert data["runs"] == ["2026-05-01", "2026-05-02", "2026-05-03"]  # the files' stems
    front = [s for s in data["shocks"] if s["channel"] == "head_acceleration_front"]
    assert len(front) == 3
    for shock, peak in zip(front, PEAKS, strict=True):
        assert set(shock) == {"run", "kp_m", "time_s", "peak_mps2", "category", "channel"}
        assert shock["kp_m"] == pytest.approx(SHOCK_KP, abs=1.0)  # within 1 m at 200 km/h
        assert shock["peak_mps2"] == pytest.approx(peak, abs=4.0)
    assert [s["category"] for s in front] == [1, 2, 2]
    (location,) = data["locations"]
    assert set(location) >= {"kp_m", "passages", "recurrence", "peaks_mps2",
                             "trend_mps2_per_passage"}
    assert location["recurrence"] == 3 and location["kp_m"] == pytest.approx(SHOCK_KP, abs=1.0)
    assert location["trend_mps2_per_passage"] == pytest.approx(5.0, abs=2.0)
    assert (out / "shock_map.png").is_file()


def test_strip_modes_command(files: dict[str, Path], tmp_path: Path,
                             capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "strips"
    code, data, _ = _run(["monitor", "strip-modes", str(files["strips"]), "-o", str(out)],
                         capsys)
    assert code == 0 and data == json.loads((out / "strip_modes.json").read_text())
    assert [s["channel"] for s in data["strips"]] == ["head_acceleration_front",
                                                     "head_acceleration_rear"]
    for strip, truth in zip(data["strips"], STRIPS_HZ, strict=True):
        assert set(strip) >= {"channel", "frequencies_hz"}
        # the PSD peak of a 3 % mode, f sqrt(1 - 2ζ²), within 0.5 Hz (2 bins) from 60 s
        (found,) = strip["frequencies_hz"]
        assert found == pytest.approx(truth * math.sqrt(1 - 2 * 0.03**2), abs=0.5)
    assert (out / "strip_spectra.png").is_file()


def test_invalid_tokens_are_reported_by_the_command(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    run = sy.pan_head_run(np.random.default_rng(3), duration_s=20.0, fs=1000.0,
                          shocks=[sy.Shock(10400.0, 30.0)])
    path = write_run_file(run, tmp_path / "r.csv")
    lines = path.read_text().splitlines()
    head = sum(1 for line in lines if line.startswith("#")) + 1
    for k, token in enumerate(["", "NaN", "inf", "-inf", "inv", "invalid", "N/A"]):
        cells = lines[head + 5000 + k].split(",")
        cells[3] = token  # head_acceleration_front
        lines[head + 5000 + k] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    code, data, _ = _run(["monitor", "shocks", str(path), "-o", str(tmp_path / "o")], capsys)
    assert code == 0
    assert data["inputs"][0]["invalid_samples"]["head_acceleration_front"] == 7
    assert data["inputs"][0]["invalid_samples"]["head_acceleration_rear"] == 0
    front = [s for s in data["shocks"] if s["channel"] == "head_acceleration_front"]
    assert len(front) == 1 and front[0]["kp_m"] == pytest.approx(10400.0, abs=1.0)


def _bad_inputs(files: dict[str, Path], base: Path) -> list[tuple[list[str], str]]:
    (base / "text.csv").write_bytes(b"\x00\x01\x02 not a table")
    (base / "zero.csv").write_text("time,speed,axle_box_acceleration\n"
                                   + "".join(f"{i / 1000},0,{i % 7}\n" for i in range(2000)))
    (base / "short.csv").write_text("time,speed,axle_box_acceleration,head_acceleration_front\n"
                                    + "".join(f"{i / 1000},30,{i % 7},{i % 5}\n"
                                              for i in range(2000)))
    aba, pan = str(files["aba"]), str(files["pass0"])
    return [
        (["wheel-flats", str(base / "missing.csv")], "run file"),
        (["wheel-flats", str(base / "text.csv")], "run file"),
        (["wheel-flats", pan], "columns.axle_box_acceleration"),
        (["corrugation", pan], "columns.axle_box_acceleration"),
        (["strip-modes", aba], "columns.head_acceleration_front"),
        (["shocks", aba], "columns.head_acceleration_front"),
        (["wheel-flats", aba, "--columns", "speed=v_kmh"], "columns.speed"),
        (["wheel-flats", str(base / "zero.csv")], "speed"),
        (["shocks", str(base / "zero.csv"), "--columns",
          "head_acceleration_front=axle_box_acceleration"], "speed"),
        (["wheel-flats", str(base / "short.csv")], "run"),  # 60 m, a 13 s window is 390 m
        (["strip-modes", str(base / "short.csv")], "run"),  # 2 s, a segment is 4 s
        (["corrugation", aba, "--bands", "30-10"], "--bands"),
        (["corrugation", aba, "--segment-m", "0"], "--segment-m"),
        (["corrugation", aba, "--wheel-circumference", "big"], "--wheel-circumference"),
        (["corrugation", aba, "--wheel-circumference", "-2.9"], "--wheel-circumference"),
        (["corrugation", aba, "--wheel-circumference", "2.9", "--wheel-revolutions", "1"],
         "--wheel-revolutions"),
        (["shocks", pan, "--thresholds", "10,20,30"], "--thresholds"),
        (["shocks", pan, "--thresholds", "40,30,20,10"], "--thresholds"),
        (["wheel-flats", aba, "--columns", "speedv_kmh"], "--columns"),
        (["wheel-flats", aba, "--scale", "pressure=2"], "--scale"),
    ]


def test_bad_input_exits_2_naming_the_field_and_writes_nothing(
        files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for k, (args, field) in enumerate(_bad_inputs(files, tmp_path)):
        out = tmp_path / f"out{k}" / "nested"
        code = main(["monitor", *args, "-o", str(out), "--quiet"])
        err = capsys.readouterr().err.strip()
        assert code == 2, (args, err)
        assert err.startswith(f"error: {field}") and "\n" not in err, (args, err)
        assert not out.exists() and not out.parent.exists(), args


def test_existing_output_is_refused_before_the_work(files: dict[str, Path], tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "full"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert main(["monitor", "strip-modes", str(files["strips"]), "-o", str(out), "-q"]) == 2
    assert "error: -o/--output" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


@pytest.mark.slow  # 4 s: every command twice
def test_small_chunks_give_the_same_kpis(files: dict[str, Path], tmp_path: Path) -> None:
    """The commands stream their files: chunks of 3 s (shocks), 20 s (strip modes) or 4 s
    (wheel) give the results of one chunk (the same KP to 1 µm, peaks to 0.1 m/s²) and the
    truth within the whole-file tolerances."""
    from pantocat.monitoring.commands import monitor_shocks, monitor_strip_modes, monitor_wheel_flats

    paths = [files[f"pass{p}"] for p in range(3)]
    whole = monitor_shocks(paths, tmp_path / "a")
    chunked = monitor_shocks(paths, tmp_path / "b", chunk_rows=3000)
    assert len(chunked["shocks"]) == len(whole["shocks"])
    for a, b in zip(whole["shocks"], chunked["shocks"], strict=True):
        assert b["kp_m"] == pytest.approx(a["kp_m"], abs=1e-6)
        # the detector removes each piece's median: a chunk's differs from the run's by a few
        # hundredths of m/s² (the strip's 1.5 m/s² RMS background)
        assert b["peak_mps2"] == pytest.approx(a["peak_mps2"], abs=0.1)
    strips = monitor_strip_modes(files["strips"], tmp_path / "c", chunk_rows=20_000)
    for strip, truth in zip(strips["strips"], STRIPS_HZ, strict=True):
        assert strip["frequencies_hz"][0] == pytest.approx(truth * math.sqrt(1 - 2 * 0.03**2),
                                                           abs=0.5)
    wheel = monitor_wheel_flats(files["aba"], tmp_path / "d", window_s=4.0, chunk_rows=40_000)
    assert wheel["flat_detected"]
    assert wheel["circumference_m"] == pytest.approx(math.pi * DIAMETER, abs=3e-3)
    # corrugation with the wheel content removed (auto): 2 s chunks give the one-chunk sections
    from pantocat.monitoring.commands import monitor_corrugation

    one = monitor_corrugation(files["flat"], tmp_path / "e")
    small = monitor_corrugation(files["flat"], tmp_path / "f", chunk_rows=40_000)
    assert small["wheel_circumference_m"] == pytest.approx(one["wheel_circumference_m"], abs=1e-4)
    assert [(s["band_m"], round(s["kp_from_m"], 2), round(s["kp_to_m"], 2)) for s in
            small["sections"]] == [(s["band_m"], round(s["kp_from_m"], 2), round(s["kp_to_m"], 2))
                                   for s in one["sections"]]
    assert small["sections"][0]["rms"] == pytest.approx(one["sections"][0]["rms"], rel=1e-3)
