"""gaitlab's sweeper runs jobs from configs composed once: the same configs as Hydra's.

``hydra_plugins.gaitlab_sweeper._jobs`` makes each job's config, key and ``.hydra`` files
from one composition per shape of the command line; they must be what Hydra's own
composition of that job gives (in process, no job is run).
"""

from __future__ import annotations

import copy

import pytest
from hydra import compose, initialize_config_dir
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf, open_dict, read_write

from gaitlab.config import config_dir, register_configs
from gaitlab.layout import config_job_key
from hydra_plugins.gaitlab_sweeper._jobs import (
    CachedYaml,
    NotTemplated,
    SweepConfigs,
    in_process_refusal,
    to_yaml,
)

JOBS = [
    ["optimizer=de", "seed=3", "optimizer.F=0.7", "R=[1.0,1.0,0.9,1.0]"],
    ["optimizer=de", "seed=4", "optimizer.F=0.8", "R=[1.0,1.0,1.0,1.0]"],
    ["optimizer=sade", "seed=5", "optimizer.F=0.7", "R=[1.0,1.0,1.0,1.0]"],  # no F: composed
    ["optimizer=jde", "seed=6", "+optimizer.extra=1"],
]


@pytest.fixture
def hydra(tmp_path):
    """(config loader, master config) of a multirun into ``tmp_path``."""
    register_configs()
    with initialize_config_dir(str(config_dir()), version_base="1.3"):
        master = compose(
            "config", [f"hydra.sweep.dir={tmp_path}", "progress=false"], return_hydra_config=True
        )
        yield GlobalHydra.instance().config_loader(), master


def hydras_job(loader, master, index: int, overrides: list[str], output_dir: str):
    """Hydra's own config of a job, as its basic launcher and run_job make it."""
    cfg = loader.load_sweep_config(master, overrides)
    with open_dict(cfg):
        cfg.hydra.job.id = index
        cfg.hydra.job.num = index
    with read_write(cfg.hydra.runtime), open_dict(cfg.hydra.runtime):
        cfg.hydra.runtime.output_dir = output_dir
    task = copy.deepcopy(cfg)
    with read_write(task), open_dict(task):
        del task["hydra"]
    return cfg, task


def test_job_configs_keys_and_files_are_hydras(hydra) -> None:
    loader, master = hydra
    configs = SweepConfigs(loader, master, str)
    for index, overrides in enumerate(JOBS[:2]):
        job = configs.job(index, overrides)
        shape = configs.by_token[job.shape]
        cfg, task = hydras_job(loader, master, index, overrides, job.output_dir)
        assert job.key == config_job_key(task, dict(cfg.hydra.runtime.choices))
        assert job.output_dir.endswith(job.key)
        assert shape.config_yaml.dump(job.container) == OmegaConf.to_yaml(task)
        expected = OmegaConf.to_yaml(OmegaConf.masked_copy(cfg, "hydra"))
        assert shape.hydra_yaml.dump({"hydra": job.hydra}) == expected
        assert to_yaml(job.hydra["overrides"]["task"]) == OmegaConf.to_yaml(
            cfg.hydra.overrides.task
        )
    assert len(configs.shapes) == 1  # composed once for both


def test_a_value_a_shape_cannot_take_is_left_to_hydra(hydra) -> None:
    loader, master = hydra
    configs = SweepConfigs(loader, master, str)
    with pytest.raises(NotTemplated):
        configs.job(2, JOBS[2])  # sade has no F: Hydra's own composition reports it


def test_added_keys_make_their_own_shape(hydra) -> None:
    loader, master = hydra
    configs = SweepConfigs(loader, master, str)
    job = configs.job(3, JOBS[3])
    assert job.container["optimizer"]["extra"] == 1
    (shape_key,) = configs.shapes
    assert "+optimizer.extra=1" in shape_key and "seed=*" in shape_key


def test_expected_integer_overrides_are_what_hydras_parser_makes(hydra) -> None:
    loader, master = hydra
    configs = SweepConfigs(loader, master, str)
    parser = OverridesParser.create(config_loader=loader)
    swept = parser.parse_overrides(
        ["seed=range(0,4)", "optimizer.pop_size=8,-3", "R=[1.0,1.0,0.9,1.0]", "+x=1,2"]
    )
    configs.expect(swept)
    (jobs,) = BasicSweeper.split_arguments(swept, None)
    texts = {text for job in jobs for text in job if text.startswith(("seed", "optimizer"))}
    assert len(texts) == 6 and set(configs._parsed) == texts  # not the list nor the + key
    for text in texts:
        assert configs._parsed[text] == parser.parse_overrides([text])[0]


def test_cached_yaml_is_omegaconfs() -> None:
    base = {
        "a": {"long": "word " * 40, "n": 1, "nested": {"x": [1, 2], "y": "z"}},
        "b": [{"c": 1}, {"d": "e"}],
        "seed": 0,
    }
    cached = CachedYaml([("seed",), ("a", "nested", "x")])
    for seed, x in ((0, [1, 2]), (7, [3.5, "on"])):
        config = copy.deepcopy(base)
        config["seed"], config["a"]["nested"]["x"] = seed, x
        assert cached.dump(config) == OmegaConf.to_yaml(OmegaConf.create(config))


def test_callbacks_and_chdir_send_a_sweep_to_its_launcher(hydra) -> None:
    _, master = hydra
    assert in_process_refusal(master) is None
    changed = copy.deepcopy(master)
    with read_write(changed), open_dict(changed):
        changed.hydra.job.chdir = True
    assert "chdir" in in_process_refusal(changed)
    with read_write(changed), open_dict(changed):
        changed.hydra.job.chdir = False
        changed.hydra.callbacks.mine = {"_target_": "x.Y"}
    assert "mine" in in_process_refusal(changed)


def test_a_sweep_of_values_takes_its_shape_from_the_sweeps_own_config(tmp_path) -> None:
    """No composition for a shape whose jobs differ from the sweep's config in values only;
    the configs, keys and files are still Hydra's own for each job."""
    from hydra.types import RunMode

    register_configs()
    fixed = ["optimizer.generations=5", "R=[1.0,1.0,0.9,1.0]", "generator=original"]
    sweep = ["seed=range(3,6)", "optimizer.pop_size=20,30", *fixed, "progress=false"]
    with initialize_config_dir(str(config_dir()), version_base="1.3"):
        loader = GlobalHydra.instance().config_loader()
        master = loader.load_configuration(
            "config", [*sweep, f"hydra.sweep.dir={tmp_path}"], RunMode.MULTIRUN
        )
        configs = SweepConfigs(loader, master, str)
        composed = []
        configs.loader = type("Loader", (), {})()  # what remains of Hydra's loader is used
        configs.loader.load_sweep_config = lambda *args: composed.append(args)
        configs.loader.get_group_options = loader.get_group_options
        for index, (seed, size) in enumerate([(3, 20), (4, 30), (5, 20)]):
            overrides = [f"seed={seed}", f"optimizer.pop_size={size}", *fixed, "progress=false"]
            job = configs.job(index, overrides)
            shape = configs.by_token[job.shape]
            cfg, task = hydras_job(loader, master, index, overrides, job.output_dir)
            assert job.container["seed"] == seed and job.container["optimizer"]["pop_size"] == size
            assert job.key == config_job_key(task, dict(cfg.hydra.runtime.choices))
            assert shape.config_yaml.dump(job.container) == OmegaConf.to_yaml(task)
            expected = OmegaConf.to_yaml(OmegaConf.masked_copy(cfg, "hydra"))
            assert shape.hydra_yaml.dump({"hydra": job.hydra}) == expected
        assert composed == [] and len(configs.shapes) == 1
        # a job with a group choice of its own is composed by Hydra
        configs.loader = loader
        job = configs.job(3, ["seed=3", "optimizer.pop_size=20", *fixed[:2], "progress=false"])
        assert job.container["generator"]["_target_"].endswith("ModifiedCPG")


def test_a_sweep_of_groups_composes_each_choice_once(tmp_path) -> None:
    from hydra.types import RunMode

    register_configs()
    with initialize_config_dir(str(config_dir()), version_base="1.3"):
        loader = GlobalHydra.instance().config_loader()
        master = loader.load_configuration(
            "config",
            ["seed=0-2", "optimizer=sade,de", "progress=false", f"hydra.sweep.dir={tmp_path}"],
            RunMode.MULTIRUN,
        )
        configs = SweepConfigs(loader, master, str)
        jobs = [
            configs.job(k, [f"seed={seed}", f"optimizer={name}", "progress=False"])
            for k, (seed, name) in enumerate((s, n) for s in range(3) for n in ("sade", "de"))
        ]
        assert len(configs.shapes) == 2
        assert [job.container["optimizer"]["_target_"].rsplit(".", 1)[-1] for job in jobs] == [
            "SaDE", "DE", "SaDE", "DE", "SaDE", "DE"
        ]  # fmt: skip
