"""What the pymavlink flight scripts share: connect to an emulated
vehicle as a ground station (system 255, component 190): an ArduPilot
vehicle on its TCP port, or a PX4 on its GCS link (`udpin:`); check its
heartbeat, ask an ArduPilot for every stream, and wait for messages and
acks in simulated time. Any expectation that fails prints FAIL and exits 1."""

import sys
import time

from pymavlink import mavutil


def fail(msg):
    print(f"FAIL: {msg}", flush=True)
    sys.exit(1)


class GroundStation:
    def __init__(self, port, speedup, vehicle_type, name, stream_hz, px4=False):
        """`px4`: listen on PX4's GCS link (UDP `port`), which streams
        without being asked; otherwise connect to ArduPilot's TCP `port`
        and ask for every stream at `stream_hz`."""
        self.speedup = speedup
        self.px4 = px4
        address = f"udpin:127.0.0.1:{port}" if px4 else f"tcp:127.0.0.1:{port}"
        autopilot = mavutil.mavlink.MAV_AUTOPILOT_PX4 if px4 else mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
        self.m = mavutil.mavlink_connection(address, source_system=255, source_component=190)
        hb = self.m.wait_heartbeat(timeout=20)
        if hb is None:
            fail("no heartbeat")
        if hb.autopilot != autopilot or hb.type != vehicle_type:
            fail(f"heartbeat is not an {name}: {hb}")
        self.heartbeat = hb
        if not px4:
            self.m.mav.request_data_stream_send(
                self.m.target_system, self.m.target_component, mavutil.mavlink.MAV_DATA_STREAM_ALL, stream_hz, 1
            )

    def sim(self, seconds):
        """Wall-clock timeout for `seconds` of simulated time, with slack."""
        return seconds / self.speedup + 5.0

    def wait(self, pred, kinds, seconds, what):
        deadline = time.time() + self.sim(seconds)
        while time.time() < deadline:
            msg = self.m.recv_match(type=kinds, blocking=True, timeout=0.5)
            if msg is not None and pred(msg):
                return msg
        fail(f"timed out waiting for {what}")

    def ack(self, command, seconds=5):
        return self.wait(lambda a: a.command == command, "COMMAND_ACK", seconds, f"COMMAND_ACK of {command}")

    def arm_when_ready(self, seconds=90):
        """Arm as a user's script arms a real SITL, in the mode already set:
        wait for the pre-arm bit (computed for the current mode), arm, and
        take FAILED with the vehicle's reason ("Arm: ..." / "PreArm: ...")
        as "not yet", trying again every simulated second until `seconds`
        of simulated time have passed. Returns the refusals' reasons."""
        prearm = mavutil.mavlink.MAV_SYS_STATUS_PREARM_CHECK
        self.wait(lambda s: s.onboard_control_sensors_health & prearm, "SYS_STATUS", seconds, "pre-arm checks to pass")
        deadline = time.time() + self.sim(seconds)
        reasons = []
        while time.time() < deadline:
            self.m.arducopter_arm()
            reason = None
            while True:
                msg = self.m.recv_match(type=["COMMAND_ACK", "STATUSTEXT"], blocking=True, timeout=self.sim(5))
                if msg is None:
                    fail("no COMMAND_ACK to ARM")
                if msg.get_type() == "STATUSTEXT" and msg.text.startswith(("Arm: ", "PreArm: ")):
                    reason = msg.text
                elif msg.get_type() == "COMMAND_ACK" and msg.command == mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
                    break
            if msg.result == 0:
                self.m.motors_armed_wait()
                return reasons
            if msg.result != mavutil.mavlink.MAV_RESULT_FAILED or reason is None:
                fail(f"arm refused: result {msg.result}, reason {reason}")
            print(f"arm: not yet ({reason})", flush=True)
            reasons.append(reason)
            time.sleep(1.0 / self.speedup)
        fail(f"not armed after {seconds} s: {reasons[-1:]}")

    def arm_by_command(self, seconds=60):
        """Arm with MAV_CMD_COMPONENT_ARM_DISARM as QGroundControl arms a
        PX4, taking a refusal as "not yet" until `seconds` of simulated time
        have passed."""
        arm = mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM
        deadline = time.time() + self.sim(seconds)
        while True:
            self.m.mav.command_long_send(self.m.target_system, self.m.target_component, arm, 0, 1, 0, 0, 0, 0, 0, 0)
            a = self.ack(arm)
            if a.result == 0:
                return
            if time.time() > deadline:
                fail(f"not armed: {a.result}")
            time.sleep(1.0 / self.speedup)
