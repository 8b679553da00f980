"""A study protocol held as data: the conditions, their order rule, the phase lengths and the
questionnaires (docs/study-metrics.md). Structural checks live here; whether each condition's
robot profile exists is checked by protocol_loader.py, which also turns mistakes into Problems.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator

from telesim_gui.core.config.types import NonNegative, Positive, Section, unique_or_raise
from telesim_gui.core.study.counterbalance import Order, condition_indices, cycle_length
from telesim_gui.core.study.questionnaires import BUILTIN, Questionnaire, builtin

SCHEMA_VERSION = 1

# The --source forms of docs/command-line.md: a bare name, or a prefix that needs a rest.
SOURCE_NAMES = ("virtual", "autopilot", "spacemouse", "openvr")
SOURCE_PREFIXES = ("openvr:", "script:", "udp://", "ros://", "replay:")


AssistMode = Literal["direct", "assisted_grasp", "blend"]
ASSIST_MODES: tuple[str, ...] = ("direct", "assisted_grasp", "blend")
# The parameters each mode reads: one set, away from its default, for a mode that ignores it is
# a mistake in the file (a study run with a setting that did nothing), so it is said, not kept.
# (Defaults pass: the journal's snapshot of a protocol writes every value out.)
MODE_PARAMETERS: dict[str, tuple[str, ...]] = {
    "direct": (),
    "assisted_grasp": ("reach_m", "approach_m", "speed_m_s", "turn_rad_s"),
    "blend": ("approach_m", "speed_m_s", "turn_rad_s", "max_blend", "gain", "scale_m", "wander_m", "weight_rate"),
}


class Assistance(Section):
    """How the twin helps in a condition (docs/assistance.md, "Assistance modes"): `direct`, not at
    all; `assisted_grasp`, the final approach to a cube or the tower's top while the assist input
    is held within `reach_m`; `blend`, the operator's target leaned towards the goal the twin
    predicts, by its confidence, never more than `max_blend`. Held here, on the study's floor,
    because a protocol is checked before any twin is built; core/task/assist/ runs it."""

    mode: AssistMode = Field("direct", description="direct, assisted_grasp or blend")
    reach_m: Positive = Field(0.12, le=0.5, description="assisted_grasp: how near a cube's centre the TCP (or the "
                              "held cube the tower's top) must be for the assist to start (m)")
    approach_m: NonNegative = Field(0.05, le=0.2, description="assisted_grasp: how far above a cube or the tower's "
                                    "top the twin lines the gripper up before it descends; blend: the highest "
                                    "above its goal the blend pulls the hand down to, and how far over the "
                                    "place pose it lifts a held cube (m)")
    speed_m_s: Positive = Field(0.15, le=0.25, description="the twin's hand speed: the approach's pace, the "
                                "blend's pull's (m/s; the autopilot's careful operator goes 0.25)")
    turn_rad_s: Positive = Field(1.0, le=1.2, description="the twin's turning speed (rad/s)")
    max_blend: NonNegative = Field(0.6, lt=1.0, description="blend: the largest share of the target the twin "
                                   "takes; below 1, so the operator always overrules it")
    gain: Positive = Field(1.0, le=10.0, description="blend: weight = min(max_blend, confidence × gain × trust)")
    scale_m: Positive = Field(0.05, le=1.0, description="blend: the goal predictor's temperature β (m)")
    wander_m: Positive = Field(0.10, le=1.0, description="blend: trust = exp(-excess / wander_m), the path's "
                               "detour from the best goal fading the weight (m)")
    weight_rate: Positive = Field(1.0, le=10.0, description="blend: how fast the weight may change (per s)")

    @model_validator(mode="after")
    def _parameters_of_its_mode(self) -> Assistance:
        fields = type(self).model_fields
        ignored = sorted(name for name in set(self.model_fields_set) - {"mode"} - set(MODE_PARAMETERS[self.mode])
                         if getattr(self, name) != fields[name].default)
        if ignored:
            reads = ", ".join(MODE_PARAMETERS[self.mode]) or "no parameters"
            raise ValueError(f"{', '.join(ignored)}: not read in mode {self.mode} (it reads {reads})")
        return self


def _assistance_ref(value: object) -> object:
    """`assistance: blend` is short for `assistance: {mode: blend}`."""
    return {"mode": value} if isinstance(value, str) else value


class Condition(Section):
    """One way of teleoperating that every participant tries: a robot driven from a controller."""

    name: str = Field(min_length=1, description="how results name it, e.g. 'UR3'")
    robot: str = Field(min_length=1, description="robot profile: a name (ur3_t42, baxter:left) or a YAML file")
    controller: str = Field(min_length=1, description="what the participant holds, e.g. 'SenseGlove + Vive tracker'")
    source: str = Field("virtual", description="the pose source, as --source takes it")
    gripper: str = Field("sim", description="the gripper output, as --gripper takes it")
    assistance: Assistance = Field(default_factory=Assistance,
                                   description="how the twin helps: direct (default), assisted_grasp or blend")
    description: str = ""

    @field_validator("assistance", mode="before")
    @classmethod
    def _named_assistance(cls, value: object) -> object:
        return _assistance_ref(value)

    @field_validator("source")
    @classmethod
    def _known_source(cls, spec: str) -> str:
        if spec in SOURCE_NAMES or any(spec.startswith(p) and len(spec) > len(p) for p in SOURCE_PREFIXES):
            return spec
        forms = ", ".join((*SOURCE_NAMES, "openvr:SERIAL", "script:NAME", "udp://HOST:PORT?id=ID",
                           "ros://HOST:PORT/TOPIC", "replay:FILE"))
        raise ValueError(f"'{spec}' is not a pose source (use one of {forms})")

    @field_validator("gripper")
    @classmethod
    def _some_gripper(cls, spec: str) -> str:
        if not spec.strip():
            raise ValueError("needs a gripper (sim, t42:PORT, t42:auto, …)")
        return spec


def _questionnaire_ref(value: object) -> object:
    """A built-in questionnaire may be named instead of written out."""
    if isinstance(value, str):
        if value not in BUILTIN:
            raise ValueError(f"no built-in questionnaire '{value}' (built-in: {', '.join(BUILTIN)})")
        return BUILTIN[value]
    return value


class QuestionnairePlan(Section):
    """What is asked before the first condition and after each one. The SEQ is always asked after
    a condition (it is one of the study's results), first, whether or not it is listed."""

    pre: Questionnaire = Field(default_factory=lambda: builtin("telesim-pre"))
    after_condition: list[Questionnaire] = Field(default_factory=lambda: [builtin("seq")])

    @field_validator("pre", mode="before")
    @classmethod
    def _named_pre(cls, value: object) -> object:
        return _questionnaire_ref(value)

    @field_validator("after_condition", mode="before")
    @classmethod
    def _named_after(cls, value: object) -> object:
        return [_questionnaire_ref(v) for v in value] if isinstance(value, list) else value

    @field_validator("after_condition")
    @classmethod
    def _seq_first_and_ids_unique(cls, value: list[Questionnaire]) -> list[Questionnaire]:
        if not any(item.id == "seq" for q in value for item in q.items):
            value = [builtin("seq"), *value]
        seen: dict[str, str] = {}
        for q in value:
            for item in q.items:
                if item.id in seen:
                    raise ValueError(f"item '{item.id}' is asked twice (in '{seen[item.id]}' and '{q.name}')")
                seen[item.id] = q.name
        return value


class StudyCamera(Section):
    """A camera the study films each phase with (its front or side view): shown in the Cameras
    dock while the study is open and recorded beside the twin in every phase's recording.
    Whether the spec opens a camera is the window's to find (the dock says it), since the
    protocol is checked before any device is touched."""

    name: str = Field(min_length=1, max_length=40, pattern=r"^[A-Za-z0-9][A-Za-z0-9_-]*$",
                      description="how the recording names it: letters, digits, - and _, e.g. 'front'")
    spec: str = Field(min_length=8, description="the camera: camera:0, camera:name=C920, camera:rtsp://…, camera:file=PATH")

    @field_validator("spec")
    @classmethod
    def _a_camera_spec(cls, spec: str) -> str:
        if not spec.startswith("camera:") or not spec[len("camera:"):].strip():
            raise ValueError("must be a camera spec: camera:0, camera:name=C920, camera:rtsp://HOST/PATH, "
                             "camera:http://HOST:PORT/PATH or camera:file=PATH")
        return spec


class CameraRecording(Section):
    """How the study's cameras are recorded: pictures per second (at most the camera's own
    rate) and JPEG quality (1-100; 80 is ~30-50 KB a 640x480 picture)."""

    fps: Positive = Field(30.0, le=120.0, description="pictures recorded per second, per camera")
    quality: int = Field(80, ge=1, le=100, description="JPEG quality")


class Protocol(Section):
    """A within-subject study: every participant runs every condition, each as a training phase
    (no task) then a task phase, then answers the after-condition questionnaires."""

    schema_version: int = Field(SCHEMA_VERSION, description="the protocol file format")
    name: str = Field(min_length=1)
    description: str = ""
    conditions: list[Condition] = Field(min_length=1)
    order: Order = "latin_square"
    training_s: NonNegative = Field(300.0, description="training phase length; 0 = no training")
    task_s: Positive = Field(600.0, description="task phase length")
    questionnaires: QuestionnairePlan = Field(default_factory=QuestionnairePlan)
    cameras: list[StudyCamera] = Field(default_factory=list, max_length=4,
                                       description="the study's cameras (none: no video is recorded)")
    camera_recording: CameraRecording = Field(default_factory=CameraRecording)

    @field_validator("schema_version")
    @classmethod
    def _readable_version(cls, version: int) -> int:
        if version != SCHEMA_VERSION:
            raise ValueError(f"this build reads protocol schema {SCHEMA_VERSION}, not {version}")
        return version

    @field_validator("conditions")
    @classmethod
    def _named_uniquely(cls, conditions: list[Condition]) -> list[Condition]:
        unique_or_raise((c.name for c in conditions), "condition names")
        return conditions

    @field_validator("cameras")
    @classmethod
    def _cameras_named_uniquely(cls, cameras: list[StudyCamera]) -> list[StudyCamera]:
        unique_or_raise((c.name for c in cameras), "camera names")
        unique_or_raise((c.spec for c in cameras), "camera specs")
        return cameras

    def order_for(self, participant_number: int) -> list[Condition]:
        """The conditions in the order this participant meets them (participant 1: as listed)."""
        return [self.conditions[i] for i in condition_indices(self.order, len(self.conditions), participant_number)]

    @property
    def cycle(self) -> int:
        """Participants per full counterbalancing cycle: recruit a multiple of it."""
        return cycle_length(self.order, len(self.conditions))

    def condition(self, name: str) -> Condition:
        for condition in self.conditions:
            if condition.name == name:
                return condition
        raise KeyError(f"no condition '{name}' in protocol '{self.name}'")

    def phase_length_s(self, phase: str) -> float:
        return self.training_s if phase == "training" else self.task_s
