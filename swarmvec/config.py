"""Config composition: conf/ (shipped inside the package as swarmvec/conf when
installed) composed with Hydra's compose API."""
from __future__ import annotations

from pathlib import Path

from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf


def conf_dir() -> Path:
    here = Path(__file__).resolve().parent
    for cand in (here / "conf", here.parent / "conf"):
        if (cand / "config.yaml").is_file():
            return cand
    raise FileNotFoundError("swarmvec: conf/config.yaml not found beside the package")


def compose_one(overrides: list[str] | None = None) -> dict:
    """One composed config as a plain dict."""
    with initialize_config_dir(config_dir=str(conf_dir()), version_base=None):
        cfg = compose(config_name="config", overrides=list(overrides or []))
    return OmegaConf.to_container(cfg, resolve=True)
