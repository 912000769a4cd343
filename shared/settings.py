"""Service settings: defaults, then a YAML settings file, then the environment.

Precedence (highest first): explicit arguments, `<SERVICE>_<FIELD>` environment variables,
`CABLEROUTE_<FIELD>` environment variables (common to every service, e.g.
`CABLEROUTE_CELL`), the settings file (`CABLEROUTE_SETTINGS_FILE` or `--config`), defaults.
A settings file may hold common keys at its top level and a section per service.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, ClassVar, Literal

import yaml
from pydantic import Field, field_validator
from pydantic.fields import FieldInfo
from pydantic_settings import (
    BaseSettings,
    EnvSettingsSource,
    PydanticBaseSettingsSource,
    SettingsConfigDict,
)

from shared.errors import ConfigError
from shared.keys import check_name
from shared.strict_yaml import describe, load_yaml

SETTINGS_FILE_ENV = "CABLEROUTE_SETTINGS_FILE"


class _YamlFileSource(PydanticBaseSettingsSource):
    """Values from the settings file: top-level keys overlaid by the service's section."""

    def __init__(self, settings_cls: type[BaseSettings], service: str) -> None:
        super().__init__(settings_cls)
        self._data = _read_settings_file(service, set(settings_cls.model_fields))

    def get_field_value(self, field: FieldInfo, field_name: str) -> tuple[Any, str, bool]:
        return self._data.get(field_name), field_name, False

    def __call__(self) -> dict[str, Any]:
        return dict(self._data)


def _read_settings_file(service: str, fields: set[str]) -> dict[str, Any]:
    path = os.environ.get(SETTINGS_FILE_ENV)
    if not path:
        return {}
    try:
        data = load_yaml(Path(path).read_text(encoding="utf-8")) or {}
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read settings file: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {describe(exc)}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a settings file must be a mapping")
    section = data.get(service) or {}
    if not isinstance(section, dict):
        raise ConfigError(f"{path}: section {service!r} must be a mapping")
    merged = {k: v for k, v in data.items() if k in fields}
    merged.update(section)
    return merged


class ServiceSettings(BaseSettings):
    """Settings every service has. Subclasses set `service` and `env_prefix`."""

    model_config = SettingsConfigDict(extra="forbid", frozen=True)
    service: ClassVar[str] = "service"

    cell: str = Field("cell1", description="the cell's name, the second key segment")
    zenoh_connect: list[str] = Field(
        default_factory=lambda: ["tcp/127.0.0.1:7447"], description="router endpoints"
    )
    zenoh_config_file: Path | None = Field(None, description="base Zenoh JSON5 configuration")
    zenoh_user: str | None = None
    zenoh_password: str | None = Field(None, repr=False)
    log_level: Literal["DEBUG", "INFO", "WARNING", "ERROR"] = "INFO"
    log_format: Literal["json", "text"] = "json"
    heartbeat_period_s: float = Field(1.0, gt=0)

    @field_validator("cell")
    @classmethod
    def _cell(cls, value: str) -> str:
        return check_name("cell", value)

    @classmethod
    def settings_customise_sources(
        cls,
        settings_cls: type[BaseSettings],
        init_settings: PydanticBaseSettingsSource,
        env_settings: PydanticBaseSettingsSource,
        dotenv_settings: PydanticBaseSettingsSource,
        file_secret_settings: PydanticBaseSettingsSource,
    ) -> tuple[PydanticBaseSettingsSource, ...]:
        common = EnvSettingsSource(settings_cls, env_prefix="CABLEROUTE_")
        return (init_settings, env_settings, common, _YamlFileSource(settings_cls, cls.service))
