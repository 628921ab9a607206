"""Every shipped config composes and validates (lightning-hydra-template style)."""

import itertools

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import OmegaConf

from lash_cli.commands import config_dir
from lash_cli.schema import DiscoverConfig

ROOT = config_dir()


def options(group: str) -> list[str]:
    return sorted(p.stem for p in (ROOT / group).glob("*.yaml"))


@pytest.mark.parametrize(
    "env, laplacian, explorer",
    list(itertools.product(options("env"), options("laplacian"), options("explorer"))),
)
def test_discover_config_composes_and_validates(env, laplacian, explorer):
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(ROOT), version_base="1.3"):
        cfg = compose(
            "discover", overrides=[f"env={env}", f"laplacian={laplacian}", f"explorer={explorer}"]
        )
    plain = OmegaConf.to_container(cfg, resolve=True)
    dcfg = DiscoverConfig.from_mapping(plain)
    assert dcfg.env.name == env and dcfg.laplacian.objective == laplacian
    assert dcfg.explorer["name"] == explorer


def test_launcher_configs_exist():
    assert {"joblib", "slurm"} <= set(options("hydra/launcher"))


def test_slurm_launcher_composes_with_the_plugin():
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(ROOT), version_base="1.3"):
        cfg = compose("discover", overrides=["hydra/launcher=slurm"], return_hydra_config=True)
    launcher = cfg.hydra.launcher
    assert launcher._target_.endswith("SlurmLauncher")
    assert launcher.cpus_per_task == 1 and launcher.timeout_min >= 10
