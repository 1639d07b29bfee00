"""The log and parameter variables of a stock Crazyflie 2.1 build (bitcraze/crazyflie-firmware
master), for the groups cflib's examples and the Crazyflie client read: the reference our
simulated TOC is checked against (tests/sim/test_sim_toc.py lists the gap).

Each entry: group, name, TOC type byte (log: 1..8 of log.h; param: param.h's size, float,
unsigned, extended (persistent), core and read-only bits) and, for a parameter, its default
(``platform_defaults_cf2.h`` where it comes from there).  :data:`NOT_SIMULATED` says, for each
firmware variable our TOC leaves out, why.
"""

from __future__ import annotations

from dataclasses import dataclass

LOG_U8, LOG_U16, LOG_U32, LOG_I8, LOG_I16, LOG_I32, LOG_F = 1, 2, 3, 4, 5, 6, 7
P_U8_CORE, P_U16_CORE, P_U32_CORE, P_F_CORE = 0x28, 0x29, 0x2A, 0x26
P_F_PERSISTENT, P_I8_PERSISTENT, P_U16_PERSISTENT = 0x16, 0x10, 0x19
P_U16_RO_CORE, P_U32_RO_CORE, P_U8, P_F_PERSISTENT_CORE = 0x69, 0x6A, 0x08, 0x36
P_U8_PERSISTENT_CORE = 0x38
P_U8_RO_CORE = 0x68

DECK_DRIVERS = (
    "bcActiveMarker",
    "bcAI",
    "bcBuzzer",
    "bcCPPM",
    "bcDWM1000",
    "bcFlow",
    "bcFlow2",
    "bcGTGPS",
    "bcLedRing",
    "bcLighthouse4",
    "bcMultiranger",
    "bcUSD",
    "bcZRanger",
    "bcZRanger2",
)
"""The ``deck.bc<Deck>`` parameter of each deck driver a stock Crazyflie 2.x build links in: every
one is listed, nonzero only for the decks attached (here, the Lighthouse deck alone)."""


@dataclass(frozen=True)
class FirmwareVariable:
    group: str
    name: str
    type_byte: int
    default: float = 0.0

    @property
    def full_name(self) -> str:
        return f"{self.group}.{self.name}"


def _vars(
    group: str, type_byte: int, names: str, default: float = 0.0
) -> tuple[FirmwareVariable, ...]:
    return tuple(FirmwareVariable(group, n, type_byte, default) for n in names.split())


def _gains(
    group: str, axes: str, gains: dict[str, tuple[float, ...]]
) -> tuple[FirmwareVariable, ...]:
    """``{axis: (kp, ki, kd, kff)}`` -> float|persistent params ``axis_kp`` ... ``axis_kff``."""
    out = []
    for axis in axes.split():
        for suffix, value in zip(("kp", "ki", "kd", "kff"), gains[axis], strict=True):
            out.append(FirmwareVariable(group, f"{axis}_{suffix}", P_F_PERSISTENT, value))
    return tuple(out)


def _pid(
    group: str, prefix: str, values: tuple[float, ...], ff: str = "Kff"
) -> tuple[FirmwareVariable, ...]:
    names = (f"{prefix}Kp", f"{prefix}Ki", f"{prefix}Kd", f"{prefix}{ff}")
    return tuple(
        FirmwareVariable(group, n, P_F_PERSISTENT, v) for n, v in zip(names, values, strict=True)
    )


SOURCES = {
    "stabilizer": "src/modules/src/stabilizer.c",
    "stateEstimate": "src/modules/src/stabilizer.c",
    "controller": "src/modules/src/controller/controller_pid.c",
    "posCtl": "src/modules/src/controller/position_controller_pid.c",
    "posCtlPid": "src/modules/src/controller/position_controller_pid.c",
    "velCtlPid": "src/modules/src/controller/position_controller_pid.c",
    "pid_attitude": "src/modules/src/controller/attitude_pid_controller.c",
    "pid_rate": "src/modules/src/controller/attitude_pid_controller.c",
    "motor": "src/drivers/src/motors.c (m1..m4), src/modules/src/stabilizer.c (m*req)",
    "motorPowerSet": "src/drivers/src/motors.c",
    "cpu": "src/modules/src/system.c",
    "ring": "src/deck/drivers/src/ledring12.c (in every build, deck or not)",
    "pm": "src/hal/src/pm_stm32f4.c",
    "memTst": "src/modules/src/mem.c",
    "gyro": "src/modules/src/sensors_bmi088_bmp3xx.c (deg/s)",
    "acc": "src/modules/src/sensors_bmi088_bmp3xx.c (g)",
    "deck": "src/deck/drivers/src/*.c: PARAM_ADD_CORE(PARAM_UINT8 | PARAM_RONLY, bc<Deck>, "
    "&isInit) in each deck driver",
}

FIRMWARE_LOG: tuple[FirmwareVariable, ...] = (
    *_vars("stabilizer", LOG_F, "roll pitch yaw thrust rtStab"),
    *_vars("stabilizer", LOG_U32, "intToOut"),
    *_vars("stateEstimate", LOG_F, "x y z vx vy vz ax ay az roll pitch yaw qx qy qz qw"),
    *_vars(
        "controller",
        LOG_F,
        "cmd_thrust cmd_roll cmd_pitch cmd_yaw r_roll r_pitch r_yaw "
        "accelz actuatorThrust roll pitch yaw rollRate pitchRate "
        "yawRate",
    ),
    *_vars("controller", LOG_I16, "ctr_yaw"),
    *_vars(
        "posCtl",
        LOG_F,
        "targetVX targetVY targetVZ targetX targetY targetZ bodyVX bodyVY "
        "bodyX bodyY Xp Xi Xd Xff Yp Yi Yd Yff Zp Zi Zd Zff VXp VXi VXd "
        "VXff VYp VYi VYd VYff VZp VZi VZd VZff",
    ),
    *_vars("motor", LOG_U32, "m1 m2 m3 m4"),
    *_vars("motor", LOG_I32, "m1req m2req m3req m4req"),
    *_vars("pm", LOG_F, "vbat extVbat extCurr chargeCurrent"),
    *_vars("pm", LOG_U16, "vbatMV extVbatMV"),
    *_vars("pm", LOG_I8, "state"),
    *_vars("pm", LOG_U8, "batteryLevel"),
    *_vars("memTst", LOG_U32, "errCntW"),
    *_vars("gyro", LOG_F, "x y z"),
    *_vars("acc", LOG_F, "x y z"),
)

_ATTITUDE = {
    "roll": (6.0, 3.0, 0.0, 0.0),
    "pitch": (6.0, 3.0, 0.0, 0.0),
    "yaw": (6.0, 1.0, 0.35, 0.0),
}
_RATE = {
    "roll": (250.0, 500.0, 2.5, 0.0),
    "pitch": (250.0, 500.0, 2.5, 0.0),
    "yaw": (120.0, 16.7, 0.0, 0.0),
}

FIRMWARE_PARAMS: tuple[FirmwareVariable, ...] = (
    *_vars("stabilizer", P_U8_CORE, "estimator controller stop"),
    *_gains("pid_attitude", "roll pitch yaw", _ATTITUDE),
    FirmwareVariable("pid_attitude", "yawMaxDelta", P_F_PERSISTENT, 0.0),
    FirmwareVariable("pid_attitude", "attFiltEn", P_I8_PERSISTENT, 0),
    FirmwareVariable("pid_attitude", "attFiltCut", P_F_PERSISTENT, 15.0),
    *_gains("pid_rate", "roll pitch yaw", _RATE),
    FirmwareVariable("pid_rate", "rateFiltEn", P_I8_PERSISTENT, 0),
    *_vars("pid_rate", P_F_PERSISTENT, "omxFiltCut omyFiltCut omzFiltCut", 30.0),
    *_pid("posCtlPid", "x", (2.0, 0.0, 0.0, 0.0)),
    *_pid("posCtlPid", "y", (2.0, 0.0, 0.0, 0.0)),
    *_pid("posCtlPid", "z", (2.0, 0.5, 0.0, 0.0)),
    *_vars("posCtlPid", P_F_PERSISTENT, "rLimit pLimit", 20.0),
    *_vars("posCtlPid", P_F_PERSISTENT, "xVelMax yVelMax zVelMax", 1.0),
    FirmwareVariable("posCtlPid", "thrustBase", P_U16_PERSISTENT, 36000),
    FirmwareVariable("posCtlPid", "thrustMin", P_U16_PERSISTENT, 20000),
    *_pid("velCtlPid", "vx", (25.0, 1.0, 0.0, 0.0), ff="KFF"),
    *_pid("velCtlPid", "vy", (25.0, 1.0, 0.0, 0.0), ff="KFF"),
    *_pid("velCtlPid", "vz", (25.0, 15.0, 0.0, 0.0), ff="KFF"),
    FirmwareVariable("motorPowerSet", "enable", P_U8_CORE, 0),
    *_vars("motorPowerSet", P_U16_CORE, "m1 m2 m3 m4"),
    FirmwareVariable("cpu", "flash", P_U16_RO_CORE, 1024),
    *_vars("cpu", P_U32_RO_CORE, "id0 id1 id2"),
    FirmwareVariable("ring", "effect", P_U8_PERSISTENT_CORE, 6),
    FirmwareVariable("ring", "neffect", P_U32_RO_CORE, 18),
    *_vars("ring", P_U8_CORE, "solidRed solidGreen solidBlue", 20),
    FirmwareVariable("ring", "headlightEnable", P_U8_CORE, 0),
    FirmwareVariable("ring", "emptyCharge", P_F_CORE, 3.1),
    FirmwareVariable("ring", "fullCharge", P_F_CORE, 4.2),
    FirmwareVariable("ring", "fadeColor", P_U32_CORE, 0),
    FirmwareVariable("ring", "fadeTime", P_F_CORE, 0.0),
    FirmwareVariable("pm", "lowVoltage", P_F_PERSISTENT_CORE, 3.2),
    FirmwareVariable("pm", "criticalLowVoltage", P_F_PERSISTENT_CORE, 3.0),
    FirmwareVariable("memTst", "resetW", P_U8, 0),
    *(
        FirmwareVariable("deck", name, P_U8_RO_CORE, int(name == "bcLighthouse4"))
        for name in DECK_DRIVERS
    ),
)

NOT_SIMULATED: dict[str, str] = {
    "stabilizer.rtStab": "a loop-rate counter of the firmware's stabilizer task",
    "stabilizer.intToOut": "an interrupt-to-output latency counter",
    "controller.ctr_yaw": "an internal integer yaw command of stabilizer.c",
    **{
        f"posCtl.{a}{t}": "the position PID's internal terms; the simulated closed loop is a "
        "model, not the PID"
        for a in ("X", "Y", "Z", "VX", "VY", "VZ")
        for t in ("p", "i", "d", "ff")
    },
    "pm.extVbat": "no external battery input is simulated",
    "pm.extVbatMV": "no external battery input is simulated",
    "pm.extCurr": "no current sensor is simulated",
    "pm.chargeCurrent": "no charger is simulated",
}
"""Firmware variable -> why our simulated TOC leaves it out."""
