"""Long subcommands show progress with --progress (`islands --max-period 50` and
`pwi --method points` among them: they report while they work)."""

from tumbler.cli import main


def test_islands_shows_the_periodic_orbit_search(capsys):
    assert main(["islands", "57", "57", "--eps", "0.15", "--max-period", "2", "--grid", "500",
                 "--progress", "--json"]) == 0
    err = capsys.readouterr().err
    assert "periodic orbits" in err  # the Newton search, before the classification bar
    assert main(["islands", "57", "57", "--eps", "0.15", "--max-period", "2", "--grid", "500",
                 "--no-progress", "--json"]) == 0
    assert "periodic orbits" not in capsys.readouterr().err


def test_pwi_points_shows_its_iterations(tmp_path, capsys):
    out = tmp_path / "p.png"
    assert main(["pwi", "45", "45", "--method", "points", "--iterations", "20", "--seeds", "50",
                 "--plot", str(out), "--progress"]) == 0
    assert "tracers on the cuts" in capsys.readouterr().err and out.exists()
