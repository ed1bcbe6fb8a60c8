"""The integrity of campaign directories from Python: ``read_campaign`` verifies what a
directory commits (a damaged one is a ``ValueError`` naming the file), and one campaign at a time
writes a directory (the client lock of ``distributed.monte_carlo(..., out=DIR)``; one writer per
chunk on the workers)."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

import pylander
from pylander import _pylander

CONFIG = pylander.Config().to_json()


def test_a_truncated_runs_csv_is_a_value_error(cli_campaign_dir: Path, tmp_path: Path) -> None:
    d = tmp_path / "cli"
    shutil.copytree(cli_campaign_dir, d)
    verified = pylander.read_campaign(d).verified
    assert {k: verified[k] for k in ("runs", "committed_runs", "uncommitted_bytes", "complete", "busy")} == {
        "runs": 20, "committed_runs": 20, "uncommitted_bytes": 0, "complete": 1, "busy": False
    }
    with open(d / "runs.csv", "r+b") as f:
        f.truncate(100)
    with pytest.raises(ValueError, match=r"runs\.csv: holds 100 bytes, its checkpoint commits \d+"):
        pylander.read_campaign(d)


def test_a_checkpoint_that_does_not_parse_is_a_value_error(cli_campaign_dir: Path, tmp_path: Path) -> None:
    d = tmp_path / "cli"
    shutil.copytree(cli_campaign_dir, d)
    (d / "checkpoint.json").write_text("{ not json")
    with pytest.raises(ValueError, match=r"checkpoint\.json: not a checkpoint"):
        pylander.read_campaign(d)


def _edit_json(path: Path, edit) -> None:  # type: ignore[no-untyped-def]
    """Rewrites the JSON file ``path`` with ``edit`` applied, its checksum left as it was."""
    value = json.loads(path.read_text())
    edit(value)
    path.write_text(json.dumps(value))


@pytest.mark.parametrize(
    ("file", "edit"),
    [
        ("summary.json", lambda v: v["touchdown"]["v_r"].__setitem__("mean", v["touchdown"]["v_r"]["mean"] - 0.001)),
        ("manifest.json", lambda v: v.__setitem__("seed", v["seed"] + 1)),
        ("checkpoint.json", lambda v: v.__setitem__("next_run", 10)),
        ("checkpoint.json", lambda v: v["accumulator"].__setitem__("soft", v["accumulator"]["soft"] - 1)),
    ],
)
def test_an_edited_summary_manifest_or_checkpoint_is_a_value_error_naming_it(
    cli_campaign_dir: Path, tmp_path: Path, file: str, edit: object
) -> None:
    d = tmp_path / "cli"
    shutil.copytree(cli_campaign_dir, d)
    _edit_json(d / file, edit)
    with pytest.raises(ValueError, match=rf"{file.replace('.', '[.]')}: its content has CRC-32C .* changed after it was written"):
        pylander.read_campaign(d)


def test_a_directory_of_an_older_layout_is_refused(cli_campaign_dir: Path, tmp_path: Path) -> None:
    d = tmp_path / "cli"
    shutil.copytree(cli_campaign_dir, d)
    _edit_json(d / "checkpoint.json", lambda v: v.pop("crc32c"))
    with pytest.raises(ValueError, match=r'checkpoint\.json: has no "crc32c" checksum'):
        pylander.read_campaign(d)


def test_a_directory_being_written_is_refused(cli_campaign_dir: Path, tmp_path: Path) -> None:
    d = tmp_path / "cli"
    shutil.copytree(cli_campaign_dir, d)
    lock = _pylander.lock_campaign_dir(str(d))
    with pytest.raises(ValueError, match="being written by a campaign now"):
        pylander.read_campaign(d)
    lock.release()
    assert pylander.read_campaign(d).complete


def test_an_old_summary_is_not_served_for_a_new_campaign(montecarlo_exe: Path, tmp_path: Path) -> None:
    """Campaign A (seed 1) then campaign B (seed 2) in one directory: A's summary put back is a
    ValueError, and the stored campaign's seed is the checked manifest's."""
    def fly(seed: int) -> None:
        subprocess.run([str(montecarlo_exe), "--runs", "4", "--seed", str(seed), "--quiet", "--out", str(tmp_path)],
                       check=True, timeout=600)

    fly(1)
    a = (tmp_path / "summary.json").read_bytes()
    fly(2)
    stored = pylander.read_campaign(tmp_path)
    assert stored.seed == 2 and stored.rerun(3, record=False).record == pylander.simulate(
        seed=2, run_index=3, record=False).record
    (tmp_path / "summary.json").write_bytes(a)
    with pytest.raises(ValueError, match=r"summary\.json: the summary of another campaign"):
        pylander.read_campaign(tmp_path)


def _chunked_dir(out: Path) -> None:
    """A distributed campaign's directory of two chunks, written without a cluster."""
    _pylander.prepare_campaign_dir(CONFIG, 4, 6, 1.0, 3, str(out))
    chunks = [_pylander.run_chunk_to_dir(CONFIG, 4, s, s + 3, 1.0, 1, str(out)) for s in (0, 3)]
    _pylander.finish_campaign_dir(str(out), chunks, 0.0)


def test_an_altered_or_missing_part_is_a_value_error(tmp_path: Path) -> None:
    _chunked_dir(tmp_path)
    assert pylander.read_campaign(tmp_path).verified["committed_runs"] == 6
    part = tmp_path / "runs.parquet" / "part-0000000003.parquet"
    data = bytearray(part.read_bytes())
    data[len(data) // 2] ^= 0x55
    part.write_bytes(bytes(data))
    with pytest.raises(ValueError, match=r"part-0000000003\.parquet: has CRC-32C"):
        pylander.read_campaign(tmp_path)
    part.unlink()
    with pytest.raises(ValueError, match=r"part-0000000003\.parquet: missing"):
        pylander.read_campaign(tmp_path)


def test_a_stray_part_or_an_edited_chunk_file_is_a_value_error(tmp_path: Path) -> None:
    _chunked_dir(tmp_path)
    parts = tmp_path / "runs.parquet"
    shutil.copy(parts / "part-0000000003.parquet", parts / "part-0000000003 copy.parquet")
    with pytest.raises(ValueError, match=r"part-0000000003 copy\.parquet: not a part its chunk files commit"):
        pylander.read_campaign(tmp_path)
    (parts / "part-0000000003 copy.parquet").unlink()
    chunk = tmp_path / "chunks" / "0000000000-0000000003.json"
    _edit_json(chunk, lambda v: v.__setitem__("soft", v["soft"] - 1))
    with pytest.raises(ValueError, match=r"0000000000-0000000003\.json: its content has CRC-32C"):
        pylander.read_campaign(tmp_path)


def test_a_chunk_already_written_is_not_flown_again(tmp_path: Path) -> None:
    _chunked_dir(tmp_path)
    part = tmp_path / "runs.parquet" / "part-0000000000.parquet"
    before = part.stat().st_mtime_ns
    again = _pylander.run_chunk_to_dir(CONFIG, 4, 0, 3, 1.0, 1, str(tmp_path))
    assert part.stat().st_mtime_ns == before
    assert b'"part"' in again


def test_one_campaign_at_a_time_holds_a_directory(tmp_path: Path) -> None:
    lock = _pylander.lock_campaign_dir(str(tmp_path))
    with pytest.raises(ValueError, match="is being written by another campaign"):
        _pylander.lock_campaign_dir(str(tmp_path))
    lock.release()
    _pylander.lock_campaign_dir(str(tmp_path)).release()


def test_rerun_of_a_stored_error_scale_campaign_is_its_record(montecarlo_exe: Path, tmp_path: Path) -> None:
    """A failed run of a campaign flown at twice the error budget re-flies to the same failure,
    bit for bit: the rerun takes the directory's error scale."""
    budget = Path(__file__).resolve().parents[1] / "configs" / "error-budget.toml"
    subprocess.run(
        [str(montecarlo_exe), "--config", str(budget), "--error-scale", "3", "--runs", "60", "--seed", "1",
         "--quiet", "--out", str(tmp_path)],
        check=True, timeout=600,
    )
    stored = pylander.read_campaign(tmp_path)
    assert stored.error_scale == 3.0
    table = stored.to_pandas()
    failed = table.index[~table["success"].astype(bool)]
    assert len(failed) > 0, "the campaign at 3x the budget should have a failed run to re-fly"
    i = int(failed[0])
    run = stored.rerun(i, record=False)
    row = table.iloc[i]
    assert not run.success
    assert run.record["failure"]["code"] == row["failure"]
    assert run.record["end_time"] == float(row["end_time_s"])
    assert run.record["propellant_kg"] == float(row["propellant_kg"])
    # At the budget as configured the same start flies otherwise: the scale matters here.
    plain = pylander.simulate(stored.config, seed=1, run_index=i, record=False)
    assert plain.record["end_time"] != run.record["end_time"]
