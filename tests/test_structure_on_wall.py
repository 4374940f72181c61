"""A structure standing on a tank's floor, set up as docs/interface.md shows it (the block runs here): the wall is
spliced round the structure, the coupling finds it, and the forces balance across the interface."""
import re
from pathlib import Path

import numpy as np
import pytest

from sphcouple.walls.geometry2d import WallGeometry, splice

DOC = Path(__file__).resolve().parents[1] / "docs" / "interface.md"


def doc_block():
    """The python block of the section 'A structure on a tank wall'."""
    section = DOC.read_text().split("## A structure on a tank wall", 1)[1]
    return re.search(r"```python\n(.*?)```", section, flags=re.S).group(1)


def test_doc_example_builds_in_15_lines_and_runs_balanced():
    code = doc_block()
    assert len([line for line in code.splitlines() if line.strip()]) <= 15
    space = {"__name__": "docs_example"}
    exec(compile(code, str(DOC), "exec"), space)
    sim, link = space["sim"], space["link"]
    walls = sim.fluid.walls
    chain = link.wall_chains[0][0]
    assert np.abs(walls.geometry.vertices[:, None, :] - chain[None]).sum(axis=2).min(axis=0).max() < 1e-12
    sim.run(0.25, probe_every=link.window)  # the front reaches the plate at about t = 0.15 s
    h = {k: np.asarray(v) for k, v in sim.probe_history.items()}
    scale = np.abs(h["fluid_force_x"]).max()
    assert scale > 10.0  # N per metre of depth: the water pushes the plate
    assert np.abs(h["mesh_load_x"] - h["fluid_force_x"]).max() < 1e-12 * scale
    assert np.abs(h["fluid_force_x"] + h["wall_force_on_fluid_x"]).max() < 1e-9 * scale
    assert link.structure.wetted("wet").displacement_at([(0.41, 0.15)])[0, 0] > 1e-3  # its top bends downstream


def test_splice_into_an_open_outline():
    floor = np.array([(0.0, 1.0), (0.0, 0.0), (1.0, 0.0), (1.0, 1.0)])
    bump = np.array([(0.6, 0.0), (0.6, 0.2), (0.4, 0.2), (0.4, 0.0)])  # fluid on its right: structure below-left
    joined = splice(floor, False, bump[::-1])
    assert np.allclose(joined, [(0, 1), (0, 0), (0.4, 0), (0.4, 0.2), (0.6, 0.2), (0.6, 0), (1, 0), (1, 1)])
    with pytest.raises(ValueError, match="runs against the wall's direction"):
        splice(floor, False, bump)
    with pytest.raises(ValueError, match=r"ends at \(0.4, 0.5\), which is on no edge"):
        splice(floor, False, np.array([(0.4, 0.5), (0.6, 0.0)]))


def test_splice_round_a_closed_loop_and_the_geometry_it_makes():
    """A closed outline whose edge from its last point to its first carries one end of the chain."""
    plate = np.array([(1.0, 2.0), (0.0, 2.0), (0.0, 0.0), (1.0, 0.0)])
    chain = np.array([(0.0, 1.0), (0.0, 0.5), (1.0, 0.5), (1.0, 1.0)])
    assert np.allclose(splice(plate, True, chain), [*chain, (1.0, 2.0), (0.0, 2.0)])
    geo = WallGeometry().add_polyline(plate, 0.25, fluid_side="right", closed=True, structures=[(chain, False)])
    geo.finish()
    assert geo.n_elements == (2 + 4 + 2) + 3 * 4  # every edge split into elements of at most 0.25
    with pytest.raises(ValueError, match="a closed structure chain is a wall of its own"):
        WallGeometry().add_polyline(plate, 0.25, structures=[(chain, True)])


def test_balance_holds_with_keep_out_acting():
    """The same example with `WallSystem(..., min_distance=0.25)`: the rule stops particles at the walls (its
    reactions are jumps of the fluid's momentum within a step, counted once in the window sums), and the fluid's
    momentum still measures minus the structure's load."""
    code = doc_block().replace("walls=WallSystem(tank)", "walls=WallSystem(tank, min_distance=0.25)")
    assert "min_distance=0.25" in code
    space = {"__name__": "docs_example"}
    exec(compile(code, str(DOC), "exec"), space)
    sim, link = space["sim"], space["link"]
    sim.run(0.25, probe_every=link.window)
    assert sim.fluid.walls.stops[0] > 0
    h = {k: np.asarray(v) for k, v in sim.probe_history.items()}
    scale = np.abs(h["fluid_force_x"]).max()
    assert np.abs(h["mesh_load_x"] - h["fluid_force_x"]).max() < 1e-12 * scale
    for d in "xy":
        assert np.abs(h[f"fluid_force_{d}"] + h[f"wall_force_on_fluid_{d}"]).max() < 1e-9 * scale
