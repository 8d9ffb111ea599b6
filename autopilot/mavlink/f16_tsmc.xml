<?xml version="1.0"?>
<!--
  MAVLink dialect of the F-16 TSMC flight computer.

  Everything of the stock ardupilotmega dialect (HIL_*, AOA_SSA, COMMAND_LONG, the parameter
  protocol, ...) plus the attitude-target command and the controller-status message.
  Python code is generated from this file by autopilot/mavlink/dialect.py with pymavlink's
  mavgen (MAVLink 2); never edit the generated code.

  Ids checked against every XML shipped with pymavlink 2.4.50: command 52100 and message 52500
  are unused (52000/52001 belong to csAirLink's AIRLINK_AUTH*, which ardupilotmega includes).
  Message ids above 255 need MAVLink 2 framing.
-->
<mavlink>
  <include>ardupilotmega.xml</include>
  <enums>
    <enum name="MAV_CMD">
      <entry value="52100" name="MAV_CMD_F16_ATTITUDE_TARGET" hasLocation="false" isDestination="false">
        <description>Set the attitude loop's target y_d = (angle of attack, sideslip, roll). The vehicle answers with COMMAND_ACK: ACCEPTED, or DENIED (with a STATUSTEXT saying why) for a target outside its flight envelope. The same target is accepted as MAV_CMD_USER_1 with the same parameters, for stock ground stations.</description>
        <param index="1" label="Alpha" units="deg">Angle-of-attack target.</param>
        <param index="2" label="Beta" units="deg">Sideslip target.</param>
        <param index="3" label="Phi" units="deg">Roll-angle target.</param>
        <param index="4" label="Effective time" units="s" minValue="0">Simulated time (since the simulator started) at which the target takes effect; 0: now.</param>
        <param index="5" reserved="true" default="0"/>
        <param index="6" reserved="true" default="0"/>
        <param index="7" reserved="true" default="0"/>
      </entry>
    </enum>
    <enum name="F16_CONTROLLER">
      <description>Attitude control law flying the vehicle.</description>
      <entry value="0" name="F16_CONTROLLER_TSMC">
        <description>Filtering-backstepping terminal sliding-mode controller.</description>
      </entry>
      <entry value="1" name="F16_CONTROLLER_BASELINE">
        <description>Baseline backstepping controller with the same disturbance observers.</description>
      </entry>
    </enum>
    <enum name="F16_FLIGHT_MODE">
      <description>What the flight computer is doing with the ground station's target.</description>
      <entry value="0" name="F16_FLIGHT_MODE_NORMAL">
        <description>Tracking the ground station's target with the estimated state.</description>
      </entry>
      <entry value="1" name="F16_FLIGHT_MODE_HOLD">
        <description>Failsafe: holding the last target (sensor frames or ground station stale).</description>
      </entry>
      <entry value="2" name="F16_FLIGHT_MODE_WINGS_LEVEL">
        <description>Failsafe: wings level at the trim angle of attack.</description>
      </entry>
      <entry value="3" name="F16_FLIGHT_MODE_TRUTH_FEEDBACK">
        <description>Ablation: the control law is fed the simulator's true state (HIL_STATE_QUATERNION) instead of the estimate.</description>
      </entry>
    </enum>
  </enums>
  <messages>
    <message id="52500" name="F16_CONTROLLER_STATUS">
      <description>Internal signals of the attitude controller at one control step. Axis order of every array: x1 = (alpha, beta, phi) for target, y_c, e1 and m1_hat; x2 = (p, q, r) for s and m2_hat; surfaces (elevator, aileron, rudder) for u1, u2 and surface_cmd.</description>
      <field type="uint64_t" name="time_usec" units="us">Simulated time of the sensor frame this step answered (time since the simulator started).</field>
      <field type="uint8_t" name="controller" enum="F16_CONTROLLER">Control law in use.</field>
      <field type="uint8_t" name="mode" enum="F16_FLIGHT_MODE">Flight mode.</field>
      <field type="float[3]" name="target" units="rad">Ground station's target y_d (alpha, beta, phi).</field>
      <field type="float[3]" name="y_c" units="rad">Command-filter output y_c (alpha, beta, phi).</field>
      <field type="float[3]" name="e1" units="rad">Outer tracking error e1 = x1 - y_c (alpha, beta, phi).</field>
      <field type="float[3]" name="s" units="rad/s">Terminal sliding surface S of the inner loop (p, q, r).</field>
      <field type="float[3]" name="m1_hat" units="rad/s">Outer disturbance-observer estimate M1_hat (alpha, beta, phi rates).</field>
      <field type="float[3]" name="m2_hat" units="rad/s/s">Inner disturbance-observer estimate M2_hat (p, q, r accelerations).</field>
      <field type="float[3]" name="u1" units="rad">Equivalent-control part u1 of the surface command (elevator, aileron, rudder).</field>
      <field type="float[3]" name="u2" units="rad">Reaching-law part u2 of the surface command (elevator, aileron, rudder).</field>
      <field type="float[3]" name="surface_cmd" units="rad">Surface command sent, after saturation (elevator, aileron, rudder).</field>
      <field type="uint16_t" name="rejected_samples">Sensor samples refused since start (non-finite, out of range or stale), saturating at 65535.</field>
    </message>
  </messages>
</mavlink>
