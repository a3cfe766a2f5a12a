"""The hardware path over Drake's iiwa LCM interface: the bus, the controller, the simulated station, the
loop of both in one process, their config, the safety checks and a lossy link.
"""

from acpp_drake.hardware.bus import (
    COMMAND_CHANNEL,
    PHASE,
    STATUS_CHANNEL,
    STATUS_PERIOD,
    LcmTap,
    Message,
    check_channel,
    check_lcm,
    command_timing,
    frozen_garbage,
    message_count,
    status_message,
)
from acpp_drake.hardware.config import (
    LcmLoopConfig,
    busy_cpu_seconds,
    check_config,
    controller_options,
    law_spec,
    lcm_url_option,
    make_law,
    make_lcm,
    publish_zero_torque,
    quietest,
    run_controller_alone,
    run_lcm_loop,
    run_timing,
    station_options,
    status_checks,
    timing,
)
from acpp_drake.hardware.controller import STOP_SPEED, LcmController, StatusWatchdog, build_lcm_controller
from acpp_drake.hardware.loop import LOG_NAMES, LcmLoop, LcmLoopRun, LcmRun, build_lcm_loop, simulate_lcm_loop
from acpp_drake.hardware.lossy_link import (
    CORRUPTIONS,
    FATES,
    YEARS,
    LinkFaults,
    LossyStatusPublisher,
    corrupt,
    encode_status,
    first_status_at_or_after,
)
from acpp_drake.hardware.safety import (
    CHECKS,
    FAULT_KINDS,
    FIELDS,
    STATUS_KINDS,
    TORQUE_KIND,
    CommandGuard,
    Fault,
    RawBytesSerializer,
    StatusChecks,
    StatusGuard,
    parking_switch,
)
from acpp_drake.hardware.station import CommandDecoder, LcmStation, build_lcm_station

__all__ = ["COMMAND_CHANNEL", "LcmTap", "Message", "PHASE", "STATUS_CHANNEL", "STATUS_PERIOD", "check_channel", "check_lcm", "command_timing", "frozen_garbage", "message_count", "status_message", "CHECKS", "CommandGuard", "FAULT_KINDS", "FIELDS", "Fault", "RawBytesSerializer", "STATUS_KINDS", "StatusChecks", "StatusGuard", "TORQUE_KIND", "parking_switch", "CORRUPTIONS", "FATES", "LinkFaults", "LossyStatusPublisher", "YEARS", "corrupt", "encode_status", "first_status_at_or_after", "LcmController", "STOP_SPEED", "StatusWatchdog", "build_lcm_controller", "CommandDecoder", "LcmStation", "build_lcm_station", "LOG_NAMES", "LcmLoop", "LcmLoopRun", "LcmRun", "build_lcm_loop", "simulate_lcm_loop", "LcmLoopConfig", "busy_cpu_seconds", "check_config", "controller_options", "law_spec", "lcm_url_option", "make_law", "make_lcm", "publish_zero_torque", "quietest", "run_controller_alone", "run_lcm_loop", "run_timing", "station_options", "status_checks", "timing"]
