"""Robot cards: a serial arm as a URDF file plus a TOML file of its drives.

A card (``robots/cards/<name>.toml`` for the shipped ones, any path for a
user's own) names the URDF (a data package and a path inside it, or a file
beside the card), the base pose, the tool, the locked joints, the reference
posture and, per actuated joint, the drive.  This module finds and parses
the files and builds the Pinocchio model the serial-arm family compiles
(:mod:`taskenergy.robots.serial`); the format is documented in docs/cards.md.
Every problem is one :class:`~taskenergy.errors.InputError` naming the card
and the field.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
import tomllib
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError

#: Keys of a card's top level.
CARD_SECTIONS = {"model", "urdf", "parameters", "sources", "variants", "cases"}


def shipped_cards() -> list[str]:
    """Names of the cards shipped with taskenergy, e.g. ``["panda", "scara-urdf", "ur10", "ur5"]``."""
    folder = resources.files("taskenergy.robots").joinpath("cards")
    return sorted(p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml"))


def is_card(name: str) -> bool:
    """True if ``name`` is a shipped card or a path to a ``.toml`` card."""
    return name in shipped_cards() or name.endswith(".toml") or Path(name).is_file()


@dataclass(frozen=True)
class Card:
    """The content of one card file.

    path : the card file; name, title, source : from ``[model]``;
    urdf : the resolved URDF file; parameters : ``[parameters]`` as given;
    sources : parameter name -> citation (or "GUESS: ..."); variants : name
    -> overrides; cases : name -> the ``[cases.*]`` tables (paper-case format).
    """

    path: Path
    name: str
    title: str
    source: str
    urdf: Path
    parameters: dict[str, Any]
    sources: dict[str, str]
    variants: dict[str, dict[str, Any]]
    cases: dict[str, dict[str, Any]]

    @classmethod
    def load(cls, spec: str) -> Card:
        """A shipped card by name, or a card file by path."""
        if spec in shipped_cards():
            path = Path(str(resources.files("taskenergy.robots").joinpath(f"cards/{spec}.toml")))
        else:
            path = Path(spec)
            if not path.is_file():
                raise InputError(
                    f"robot {spec!r}: neither a built-in robot, a shipped card {shipped_cards()} nor a card file"
                )
        try:
            raw = tomllib.loads(path.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise InputError(f"card {path}: not a UTF-8 TOML file ({exc})") from None
        unknown = set(raw) - CARD_SECTIONS
        if unknown:
            raise InputError(f"card {path}: unknown section(s) {sorted(unknown)}; allowed: {sorted(CARD_SECTIONS)}")
        for section in ("model", "urdf", "parameters"):
            if not isinstance(raw.get(section), dict):
                raise InputError(f"card {path}: missing section [{section}]")
        model = raw["model"]
        name = model.get("name") or path.stem
        return cls(
            path=path,
            name=str(name),
            title=str(model.get("title", name)),
            source=str(model.get("source", "")),
            urdf=resolve_urdf(raw["urdf"], path, str(name)),
            parameters=dict(raw["parameters"]),
            sources={k: str(v) for k, v in raw.get("sources", {}).items()},
            variants=raw.get("variants", {}),
            cases=raw.get("cases", {}),
        )


def data_package_roots(package: str) -> list[Path]:
    """Folders ``<prefix>/share/<package>`` of the install prefixes on ``sys.path``.

    Data-only packages (example-robot-data) install under a prefix: the
    environment's own (``sys.prefix``), or a prefix folder in site-packages
    (``cmeel.prefix``, as the PyPI wheels of the robotics stack do).
    """
    roots: list[Path] = []
    for entry in [*sys.path, sys.prefix]:
        base = Path(entry or ".")
        for cand in (base / "cmeel.prefix" / "share" / package, base / "share" / package):
            if cand.is_dir() and cand not in roots:
                roots.append(cand)
    return roots


def resolve_urdf(spec: dict[str, Any], card_path: Path, name: str) -> Path:
    """The URDF file of a card's ``[urdf]`` table: ``file`` beside the card, or ``package`` + ``path``."""
    keys = set(spec)
    if keys == {"file"}:
        path = (card_path.parent / str(spec["file"])).resolve()
        if not path.is_file():
            raise InputError(f"{name}.urdf.file = {spec['file']!r}: no such file (relative to {card_path.parent})")
        return path
    if keys == {"package", "path"}:
        package, rel = str(spec["package"]), str(spec["path"])
        roots = data_package_roots(package)
        if not roots:
            raise InputError(
                f"{name}.urdf.package = {package!r}: not installed (no share/{package} under any prefix on "
                f"sys.path; for example-robot-data: pip install example-robot-data)"
            )
        for root in roots:
            if (root / rel).is_file():
                return root / rel
        raise InputError(f"{name}.urdf.path = {rel!r}: not found in {[str(r) for r in roots]}")
    raise InputError(f"{name}.urdf: give either file = PATH (beside the card) or package = NAME and path = PATH")


def se3(xyz: Any, rpy: Any) -> Any:
    """A Pinocchio SE3 from a translation [m] and roll-pitch-yaw angles [rad] (URDF convention)."""
    import pinocchio as pin

    return pin.SE3(pin.rpy.rpyToMatrix(*np.asarray(rpy, float)), np.asarray(xyz, float))


#: Name of the frame taskenergy adds at the tool centre point.
TCP_FRAME = "taskenergy_tcp"


@contextmanager
def _fd2_captured() -> Iterator[Callable[[], str]]:
    """Send file descriptor 2 to a temporary file for the block; yield a reader of what reached it.

    urdfdom (inside Pinocchio) reports a bad URDF by writing to fd 2 from C++ (console_bridge),
    which redirecting Python's ``sys.stderr`` cannot catch: without this its lines would reach
    the terminal before taskenergy's one-line error.  fd 2 is restored in ``finally``, on errors too.
    """
    sys.stderr.flush()  # Python's own pending output goes out first, not into the file
    try:
        saved = os.dup(2)
    except OSError:  # no fd 2 (closed): nothing to capture
        yield lambda: ""
        return
    with tempfile.TemporaryFile() as tmp:

        def written() -> str:
            tmp.seek(0)
            return tmp.read().decode(errors="replace")

        os.dup2(tmp.fileno(), 2)
        try:
            yield written
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def _urdfdom_detail(text: str, limit: int = 160) -> str:
    """urdfdom's fd 2 output in one short line: without its "Error:" labels and C++ source locations."""
    lines = (re.sub(r"^(Error|Warning):\s*", "", line.strip()) for line in text.splitlines())
    detail = "; ".join(line for line in lines if line and not re.match(r"at line \d+ in \S+$", line))
    detail = " ".join(detail.split())
    return detail if len(detail) <= limit else detail[: limit - 3] + "..."


def build_model(card: Card, params: Any) -> Any:
    """The Pinocchio model of a card with validated parameters ``params``.

    The robot file is read as URDF, or as MJCF (MuJoCo XML) when its name ends in ``.xml``.

    Locked joints are removed (``pin.buildReducedModel`` at ``lock_values``),
    the base pose is composed into the first joint's placement, a frame
    :data:`TCP_FRAME` is added at the tool frame times the tool offset, the
    payload ``m_p`` is a point mass at the TCP and gravity is (0, 0, -g).
    """
    import pinocchio as pin

    where = card.name
    mjcf = card.urdf.suffix.lower() == ".xml"
    with _fd2_captured() as parser_output:  # a model that loads: urdfdom's warnings are dropped
        try:
            full = pin.buildModelFromMJCF(str(card.urdf)) if mjcf else pin.buildModelFromUrdf(str(card.urdf))
        except (RuntimeError, ValueError) as exc:
            detail = _urdfdom_detail(parser_output())
            message = " ".join((f"{exc} ({detail})" if detail else str(exc)).split())  # one line
            raise InputError(f"{where}.urdf: Pinocchio cannot read {card.urdf}: {message}") from None
    names = list(full.names)[1:]
    locked = list(params.locked_joints)
    if len(params.lock_values) != len(locked):
        raise InputError(
            f"{where}.lock_values: {len(params.lock_values)} values for {len(locked)} locked joints"
        )
    q_lock = pin.neutral(full)
    for joint, value in zip(locked, params.lock_values):
        if joint not in names:
            raise InputError(f"{where}.locked_joints: unknown joint {joint!r}; the URDF has {names}")
        jid = full.getJointId(joint)
        jm = full.joints[jid]
        if jm.nq == 2:
            q_lock[jm.idx_q : jm.idx_q + 2] = np.cos(value), np.sin(value)
        else:
            q_lock[jm.idx_q] = value
    model = pin.buildReducedModel(full, [full.getJointId(j) for j in locked], q_lock) if locked else full
    if model.njoints < 2:
        raise InputError(f"{where}: no actuated joint left after locking {locked}")
    model.jointPlacements[1] = se3(params.base_xyz, params.base_rpy) * model.jointPlacements[1]
    if not model.existFrame(params.tool_frame):
        frames = [f.name for f in model.frames]
        raise InputError(f"{where}.tool_frame = {params.tool_frame!r}: no such frame; the URDF has {frames}")
    frame = model.frames[model.getFrameId(params.tool_frame)]
    tcp = frame.placement * se3(params.tool_xyz, params.tool_rpy)
    model.addFrame(pin.Frame(TCP_FRAME, frame.parentJoint, model.getFrameId(params.tool_frame), tcp, pin.OP_FRAME))
    if params.m_p > 0:
        model.inertias[frame.parentJoint] += pin.Inertia(params.m_p, tcp.translation, np.zeros((3, 3)))
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.g]), np.zeros(3))
    return model
