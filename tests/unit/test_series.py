"""The series contract (demtriax.data.series): the LAMMPS scripts against it, its reader and the
rule for repeated steps."""
import re

import numpy as np
import pytest

from demtriax.core.paths import LMPDIR, STYLES_SOURCE
from demtriax.data import series

from run_files import frame, write_series


@pytest.mark.parametrize("columns, prefix, file_var", [
    (series.COLUMNS, "s", "series"), (series.CRUSH_COLUMNS, "c", "crush_series")])
def test_the_lammps_input_is_generated_from_the_contract(columns, prefix, file_var):
    defs, row = series.lammps_snippets(columns, prefix, file_var)
    exprs = dict(re.findall(r"^variable (\w+) equal (\S+)$", defs, re.M))
    assert list(exprs) == [f"{prefix}_{n}" for n in columns]
    assert list(exprs.values()) == [c[0] for c in columns.values()]
    title = re.search(r"print '# ([^']*)' file \$\{%s\}" % file_var, defs)
    assert title and title.group(1).split() == list(columns)
    printed = re.fullmatch(r'print "([^"]*)" append \$\{%s\} screen no' % file_var,
                           row.splitlines()[-1])
    assert printed and re.findall(r"\$\{(\w+)\}", printed.group(1)) == list(exprs)


def test_the_scripts_include_the_generated_input_and_define_no_column(tmp_path):
    """The contract is written once: no LAMMPS script spells a series variable itself."""
    assert not (tmp_path / "work").exists()
    named = series.snippet_paths(tmp_path / "work", crushing=True)   # names, writes nothing
    assert not (tmp_path / "work").exists()
    made = series.write_lammps_snippets(tmp_path / "work", crushing=True)
    assert made == named
    assert sorted(made) == ["crush_series_define", "crush_series_row", "series_define",
                            "series_row"]
    assert all((tmp_path / "work" / f"{k}.lmp").is_file() for k in made)
    stage = (LMPDIR / "shear_stage.lmp").read_text()
    assert "include ${series_define}" in stage
    assert "include ${crush_series_define}" in (LMPDIR / "crush_stage.lmp").read_text()
    row = (LMPDIR / "shear_row.lmp").read_text()
    assert "include ${series_row}" in row and "include ${crush_series_row}" in row
    for script in LMPDIR.glob("*.lmp"):
        assert not re.search(r"^variable [sc]_\w+ equal", script.read_text(), re.M), script.name


def test_fix_triax_indices_are_the_fixs_own():
    """f_triax[N] of the contract is the output fix_triax.h documents under that number."""
    doc = (STYLES_SOURCE / "fix_triax.h").read_text()
    block = doc[doc.index("Global vector"):doc.index("*/")].splitlines()[1:]
    listed = {}
    for line in block:
        for chunk in re.split(r"\s{3,}", line.strip()):
            m = re.match(r"^(\d+)(?:-\d+)?\s+(.*)$", chunk)
            if m:
                listed[int(m.group(1))] = m.group(2)
    expect = {"axial_strain": "eps_a", "vol_strain": "eps_v", "shear_strain": "eps_q",
              "p_eff": "p'", "q": "q", "volume": "V", "void_ratio": "void ratio",
              "excess_pore_pressure": "excess pore pressure", "servo_error": "servo error",
              "fluid_pressure_abs": "absolute fluid pressure", "fluid_bulk_modulus": "bulk modulus",
              "bm_stored_strain": "stored excess", "bm_bound_active": "bound active",
              "bm_bound_active_share": "share of the bm steps", "bm_air_volume": "air volume",
              "bm_dilatancy_bound": "the bound of this step",
              "bm_air_bound_share": "air criterion set the bound",
              "pore_volume": "pore-fluid volume", "sxx": "sigma xx",
              "axial_strain_rate": "axial compressive strain rate", "dt_s": "time step",
              "particle_step_min_s": "smallest particle step"}
    for name, word in expect.items():
        n = int(re.fullmatch(r"f_triax\[(\d+)\]", series.COLUMNS[name][0]).group(1))
        assert word in listed.get(n, ""), (name, n, listed.get(n))
    cyclic = {"cycle": "cycle number N", "q_aim": "the q the loading heads for",
              "double_amplitude": "double-amplitude axial strain",
              "pore_pressure_ratio": "pore-pressure ratio", "n_liq_strain": "double-amplitude",
              "n_liq_ru": "r_u first reached", "legs": "legs begun"}
    assert set(cyclic) == set(series.CYCLIC_COLUMNS)
    for name, word in cyclic.items():
        n = int(re.fullmatch(r"f_triax\[(\d+)\]", series.CYCLIC_COLUMNS[name][0]).group(1))
        assert word in listed.get(n, ""), (name, n, listed.get(n))


def test_read_gives_every_column(tmp_path):
    cols = frame()
    write_series(tmp_path / "s.txt", cols)
    got = series.read(tmp_path / "s.txt")
    assert list(got) == list(cols)
    np.testing.assert_array_equal(got["p_eff"], cols["p_eff"])
    assert got["step"].dtype == np.int64 and got["n_contacts"].dtype == np.int64
    assert np.isnan(got["fluid_pressure_abs"]).all()


def test_repeated_steps_keep_the_last_row(tmp_path):
    path = tmp_path / "s.txt"
    path.write_text("# step a b\n0 1 1\n10 2 2\n20 3 3\n10 9 9\n15 5 5\n20 4 4\n")
    got = series.read(path, required=("step", "a"))
    assert list(got["step"]) == [0, 10, 15, 20] and list(got["a"]) == [1, 9, 5, 4]
    series.clean(path, up_to_step=15)
    assert path.read_text() == "# step a b\n0 1 1\n10 9 9\n15 5 5\n"


def test_bad_files_name_the_file_and_the_fault(tmp_path):
    cols = frame(n=5)
    del cols["mech_coordination"]
    path = tmp_path / "bad.txt"
    write_series(path, cols)
    with pytest.raises(ValueError, match=r"bad\.txt: missing column\(s\): mech_coordination"):
        series.read(path)
    path.write_text("# step a\n0 1\n1 oops\n")
    with pytest.raises(ValueError, match=r"bad\.txt"):
        series.read(path, required=("step", "a"))
    path.write_text("# step a\n0 1\n1 2 3\n")
    with pytest.raises(ValueError, match=r"bad\.txt"):
        series.read(path, required=("step", "a"))
    path.write_text("step a\n0 1\n")
    with pytest.raises(ValueError, match="title"):
        series.read(path, required=())
    path.write_text("# step a a\n0 1 1\n")
    with pytest.raises(ValueError, match="repeated column name"):
        series.read(path, required=())
    with pytest.raises(FileNotFoundError):
        series.read(tmp_path / "none.txt")


def test_lammps_nan_is_kept(tmp_path):
    path = tmp_path / "s.txt"
    path.write_text("# step a\n0 -nan\n1 inf\n")
    got = series.read(path, required=("step", "a"))
    assert np.isnan(got["a"][0]) and np.isinf(got["a"][1])


def test_small_strain_outputs_are_log_spaced_below_the_first_output():
    sh = {"small_strain_from": 1e-5, "small_strain_per_decade": 4, "output_strain": 0.0025,
          "final_strain": 0.25}
    e = np.array(series.small_strain_outputs(sh))
    assert e[0] == 1e-5 and e.size == 10 and e[-1] < 0.0025
    np.testing.assert_allclose(e[1:] / e[:-1], 10 ** 0.25, rtol=1e-5)
    # the next one would be at or past the first regular output
    assert e[-1] * 10 ** 0.25 >= 0.0025 * (1 - 1e-6)
    # an output strain on the log grid is not repeated; a short run stops at its end
    assert series.small_strain_outputs({**sh, "output_strain": 1e-3})[-1] < 1e-3
    assert max(series.small_strain_outputs({**sh, "final_strain": 2e-4})) < 2e-4
    assert series.small_strain_outputs({**sh, "small_strain_from": None}) == []
