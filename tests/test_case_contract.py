"""The case/result contract (docs/output.md) for every script in cases/: a few steps of each, in-process through
its `main(argv)`, write summary.json (strict JSON, the standard keys, status complete, every listed file
present), probes.csv (header starting with t, at least one row), fields.h5 and fields.xdmf (well-formed XML).
A case the test has no options for fails `test_every_case_has_options`, so a new case joins the check."""
import importlib
import json
import sys
import xml.etree.ElementTree as ET

import pytest

from sphcouple.cli import CASES_DIR, available_cases
from sphcouple.output import FIELDS_H5, FIELDS_XDMF, PROBES, SUMMARY

sys.path.insert(0, str(CASES_DIR))

# per case, one argument list per variant: seconds each (coarsest resolution the case allows, a few steps)
OPTIONS = {
    "dam_break": {"column": ["--dx", "0.0146", "--t-end", "0.003", "--no-plot"],
                  "marrone": ["--layout", "marrone", "--dx", "0.06", "--t-end", "0.003", "--no-plot"]},
    "flexible_gate": {"implicit": ["--dx", "0.0079", "--t-end", "0.002", "--no-plot"]},
    "hydrostatic": {"tank": ["--dx", "0.05", "--t-end", "0.002", "--settle", "0"]},
    "poiseuille": {"poiseuille": ["--n-across", "10", "--t-end", "0.002"],
                   "couette": ["--flow", "couette", "--n-across", "10", "--t-end", "0.002"]},
    "taylor_green": {"periodic": ["--nx", "16", "--t-end", "0.005", "--no-plot"]},
    "turek_csm": {"CSM1": ["--case", "CSM1", "--t-end", "0.02"], "CSM3": ["--case", "CSM3", "--t-end", "0.02"]},
    "duct": {"3d": ["--n-across", "6", "--length", "1.5", "--t-end", "0.002"],
             "open": ["--open", "--n-across", "6", "--t-end", "0.002"]},
    "dam_break_3d": {"coarse": ["--dx", "0.061", "--t-end", "0.001", "--no-plot"]},
    "channel": {"open": ["--n-across", "10", "--t-end", "0.002"]},
    "channel_split": {order: ["--order", order, "--n-across", "10", "--cells", "4", "--t-end", "0.02",
                              "--average", "0.01"] for order in ("sph-mesh", "mesh-sph")},
    "cylinder_channel": {"coarse": ["--d-over-dx", "5", "--t-end", "0.002"],
                         "mesh": ["--region", "mesh", "--level", "0", "--t-end", "0.01"]},
    "wave_flume": {"coarse": ["--rows", "8", "--t-end", "0.01"]},
    "standing_wave": {"coarse": ["--rows", "8", "--t-end", "0.01"]},
    "offshore_pile": {variant: ["--width", "0.9", "--pile-distance", "0.5", "--beach", "0.5", "--t-end", "0.002",
                                *flags] for variant, flags in (("rigid", ["--rigid"]), ("elastic", []),
                                                                ("no-pile", ["--no-pile"]))},
}
SLOW = {("dam_break_3d", "coarse"),  # minutes of 3-D packing: `pytest -m slow`
        *(("offshore_pile", v) for v in ("rigid", "elastic", "no-pile"))}
SUMMARY_KEYS = {"case", "status", "parameters", "counts", "steps", "wall_seconds", "particle_steps_per_second",
                "metrics", "files", "non_finite"}


def _no_nan(name):
    raise ValueError(f"summary.json holds {name}, which is not JSON")


def test_every_case_has_options():
    assert set(available_cases()) == set(OPTIONS), "give each case in cases/ its short options in OPTIONS"


@pytest.mark.parametrize("case, args", [pytest.param(c, a, id=f"{c}-{v}",
                                                     marks=[pytest.mark.slow] if (c, v) in SLOW else [])
                                        for c, variants in OPTIONS.items() for v, a in variants.items()])
def test_case_writes_the_contract_files(case, args, tmp_path):
    out = tmp_path / "out"
    importlib.import_module(case).main(args + ["--quiet", "--out", str(out)])
    for name in (SUMMARY, PROBES, FIELDS_H5, FIELDS_XDMF):
        assert (out / name).is_file(), name
    summary = json.loads((out / SUMMARY).read_text(encoding="utf-8"), parse_constant=_no_nan)
    assert SUMMARY_KEYS <= set(summary) and summary["status"] == "complete", summary.get("errors")
    assert summary["steps"] > 0 and isinstance(summary["non_finite"], list)
    assert all((out / name).exists() for name in summary["files"]), summary["files"]
    lines = (out / PROBES).read_text(encoding="utf-8").splitlines()
    assert lines[0].split(",")[0] == "t" and len(lines) >= 2
    assert ET.parse(out / FIELDS_XDMF).getroot().tag == "Xdmf"
