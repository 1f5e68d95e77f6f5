"""The repository's DVC projects: after the README's `dvc repro`, DVC has nothing to report.

`dvc status`, `dvc checkout` and `dvc metrics` read every stage of their project. A stage that
the default `dvc repro` (the root dvc.yaml and the stages it depends on) never runs is listed by
`dvc status` as changed, makes `dvc checkout` warn "No file hash info found" and end in an
ERROR, and its metrics make `dvc metrics diff` warn that it failed to load them. So the long
studies that are not part of the default run (the comparisons) are their own DVC projects
(`dvc init --subdir`), and the main project holds only what `dvc repro` runs.
"""

from __future__ import annotations

from pathlib import Path

from tests.test_stage_deps import PROJECTS, ROOT


def test_the_main_project_holds_only_the_stages_dvc_repro_runs():
    from dvc.repo import Repo

    with Repo(str(ROOT)) as repo:
        every = {s.addressing for s in repo.index.stages}
        run = {s.addressing for s in repo.stage.collect("dvc.yaml", with_deps=True)}
    assert every == run, (f"stages the README's `dvc repro` does not run, which `dvc status` and `dvc checkout` "
                          f"list after it: {sorted(every - run)}; give their folder its own DVC project "
                          "(`dvc init --subdir`) or make a stage of dvc.yaml depend on them")
    assert len(run) > 20


def test_the_studies_outside_the_default_run_are_their_own_projects():
    studies = {p.relative_to(ROOT).as_posix() for p in PROJECTS if p != ROOT}
    assert studies == {"studies/icub2019/comparison", "studies/sim_comparison"}
    for project in PROJECTS:
        assert (project / "dvc.yaml").is_file(), project


def test_every_metrics_file_lies_inside_its_project():
    # DVC reads a metrics file only inside its own project; one outside fails to load
    from dvc.repo import Repo

    for project in PROJECTS:
        with Repo(str(project)) as repo:
            for stage in repo.index.stages:
                for out in stage.outs:
                    if out.metric:
                        path = Path(out.fs_path).resolve()
                        assert project.resolve() in path.parents, (
                            f"{Path(stage.path).relative_to(ROOT)}:{stage.name}: metrics file {path} lies "
                            f"outside its DVC project {project}: declare it as a plain output (cache: false)")


def test_every_uncached_output_of_the_main_project_is_kept_by_git():
    # an output with `cache: false` that git ignores is in neither place: `dvc checkout` and
    # `dvc pull` cannot bring it back, and `dvc status` lists it as deleted on every other clone
    import subprocess

    from dvc.repo import Repo

    with Repo(str(ROOT)) as repo:
        uncached = sorted({Path(out.fs_path).resolve().relative_to(ROOT.resolve()).as_posix()
                           for stage in repo.index.stages for out in stage.outs if not out.use_cache})
    assert uncached, "the headline metrics are kept in git (cache: false)"
    res = subprocess.run(["git", "check-ignore", "--no-index", *uncached], cwd=ROOT, capture_output=True, text=True)
    ignored = res.stdout.split()
    assert not ignored, f"outputs with cache: false that git ignores (cache them instead): {ignored}"
