<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="UR5Arm" guid="{2d68172c-b885-5814-df93-da5587afa7b5}" description="Rigid-body dynamics of the 6-joint arm of ur5_robot.urdf (base_link to tool0) from its inertials, with payload, gravity, friction and sensor noise: the plant the controller MfoscUR5 is tested on" version="0.1.0" generationTool="mfosc fmu-build" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="UR5Arm" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Lifecycle: instantiation, initialization, mode changes, termination"/>
    <Category name="logStatusWarning" description="Messages sent with status fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages sent with status fmi2Discard"/>
    <Category name="logStatusError" description="Messages sent with status fmi2Error"/>
    <Category name="logStatusFatal" description="Messages sent with status fmi2Fatal"/>
    <Category name="logAll" description="Everything, including per-step debug messages"/>
    <Category name="logStep" description="Per-step diagnostics: the integration substeps of each communication step (verbose: on only when named in fmi2SetDebugLogging, or with logAll)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="tau[1]" valueReference="0" description="Actuator torque (force for a prismatic joint), held over each communication step; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="tau[2]" valueReference="1" description="Actuator torque (force for a prismatic joint), held over each communication step; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="tau[3]" valueReference="2" description="Actuator torque (force for a prismatic joint), held over each communication step; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="tau[4]" valueReference="3" description="Actuator torque (force for a prismatic joint), held over each communication step; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="tau[5]" valueReference="4" description="Actuator torque (force for a prismatic joint), held over each communication step; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="tau[6]" valueReference="5" description="Actuator torque (force for a prismatic joint), held over each communication step; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="y[1]" valueReference="6" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="y[2]" valueReference="7" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="y[3]" valueReference="8" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="y[4]" valueReference="9" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="y[5]" valueReference="10" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="y[6]" valueReference="11" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="y[7]" valueReference="12" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="y[8]" valueReference="13" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="y[9]" valueReference="14" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="y[10]" valueReference="15" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="y[11]" valueReference="16" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="y[12]" valueReference="17" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="y[13]" valueReference="18" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="y[14]" valueReference="19" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="y[15]" valueReference="20" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="y[16]" valueReference="21" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="y[17]" valueReference="22" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="y[18]" valueReference="23" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="x_ee[1]" valueReference="24" description="Pose [p; theta] of the tip link tool0 in the frame of base_link: its position (m), and its orientation as a rotation vector (axis times angle, rad)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="x_ee[2]" valueReference="25" description="Pose [p; theta] of the tip link tool0 in the frame of base_link: its position (m), and its orientation as a rotation vector (axis times angle, rad)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="x_ee[3]" valueReference="26" description="Pose [p; theta] of the tip link tool0 in the frame of base_link: its position (m), and its orientation as a rotation vector (axis times angle, rad)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="x_ee[4]" valueReference="27" description="Pose [p; theta] of the tip link tool0 in the frame of base_link: its position (m), and its orientation as a rotation vector (axis times angle, rad)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="x_ee[5]" valueReference="28" description="Pose [p; theta] of the tip link tool0 in the frame of base_link: its position (m), and its orientation as a rotation vector (axis times angle, rad)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="x_ee[6]" valueReference="29" description="Pose [p; theta] of the tip link tool0 in the frame of base_link: its position (m), and its orientation as a rotation vector (axis times angle, rad)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="tau_g[1]" valueReference="30" description="Joint-torque sensor: actuator torque plus gravity and friction torque acting on the joint (= M qddot + C qdot); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="tau_g[2]" valueReference="31" description="Joint-torque sensor: actuator torque plus gravity and friction torque acting on the joint (= M qddot + C qdot); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="tau_g[3]" valueReference="32" description="Joint-torque sensor: actuator torque plus gravity and friction torque acting on the joint (= M qddot + C qdot); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="tau_g[4]" valueReference="33" description="Joint-torque sensor: actuator torque plus gravity and friction torque acting on the joint (= M qddot + C qdot); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="tau_g[5]" valueReference="34" description="Joint-torque sensor: actuator torque plus gravity and friction torque acting on the joint (= M qddot + C qdot); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="tau_g[6]" valueReference="35" description="Joint-torque sensor: actuator torque plus gravity and friction torque acting on the joint (= M qddot + C qdot); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="f[1]" valueReference="36" description="Contact force on the tip: 0 (this plant models no environment)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="f[2]" valueReference="37" description="Contact force on the tip: 0 (this plant models no environment)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="f[3]" valueReference="38" description="Contact force on the tip: 0 (this plant models no environment)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="energy" valueReference="39" description="Kinetic plus potential energy (gravity)" causality="output" variability="continuous" initial="calculated">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="payload_mass" valueReference="40" description="Point mass at the tip link&apos;s origin" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="gravity" valueReference="41" description="Gravity along -z of the base frame (0: off, as in the thesis)" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="viscous_friction[1]" valueReference="42" description="Viscous joint friction" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="viscous_friction[2]" valueReference="43" description="Viscous joint friction" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="viscous_friction[3]" valueReference="44" description="Viscous joint friction" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="viscous_friction[4]" valueReference="45" description="Viscous joint friction" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="viscous_friction[5]" valueReference="46" description="Viscous joint friction" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="viscous_friction[6]" valueReference="47" description="Viscous joint friction" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="coulomb_friction[1]" valueReference="48" description="Coulomb joint friction, smoothed by tanh(qdot / coulomb_velocity)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="coulomb_friction[2]" valueReference="49" description="Coulomb joint friction, smoothed by tanh(qdot / coulomb_velocity)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="coulomb_friction[3]" valueReference="50" description="Coulomb joint friction, smoothed by tanh(qdot / coulomb_velocity)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="coulomb_friction[4]" valueReference="51" description="Coulomb joint friction, smoothed by tanh(qdot / coulomb_velocity)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="coulomb_friction[5]" valueReference="52" description="Coulomb joint friction, smoothed by tanh(qdot / coulomb_velocity)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="coulomb_friction[6]" valueReference="53" description="Coulomb joint friction, smoothed by tanh(qdot / coulomb_velocity)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="coulomb_velocity" valueReference="54" description="Smoothing velocity of the Coulomb friction" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.01" min="0.0"/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="q_start[1]" valueReference="55" description="Initial joint positions; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="q_start[2]" valueReference="56" description="Initial joint positions; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="rad" start="-1.2"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="q_start[3]" valueReference="57" description="Initial joint positions; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="rad" start="1.5"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="q_start[4]" valueReference="58" description="Initial joint positions; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="rad" start="-1.9"/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="q_start[5]" valueReference="59" description="Initial joint positions; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="rad" start="-1.57"/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="q_start[6]" valueReference="60" description="Initial joint positions; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="qdot_start[1]" valueReference="61" description="Initial joint velocities" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="qdot_start[2]" valueReference="62" description="Initial joint velocities" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="qdot_start[3]" valueReference="63" description="Initial joint velocities" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="qdot_start[4]" valueReference="64" description="Initial joint velocities" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="qdot_start[5]" valueReference="65" description="Initial joint velocities" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="qdot_start[6]" valueReference="66" description="Initial joint velocities" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="max_substep" valueReference="67" description="Largest RK4 substep inside a communication step" causality="parameter" variability="fixed">
      <Real unit="s" start="0.001" min="0.0"/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="noise_std_q" valueReference="68" description="Standard deviation of the Gaussian noise on the measured q" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="noise_std_qdot" valueReference="69" description="Standard deviation of the noise on the measured qdot" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="noise_std_qddot" valueReference="70" description="Standard deviation of the noise on the measured qddot" causality="parameter" variability="fixed">
      <Real unit="rad/s2" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="noise_seed" valueReference="71" description="Seed of the measurement noise" causality="parameter" variability="fixed">
      <Integer start="1" min="0"/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="encoder_resolution" valueReference="72" description="The measured q is rounded to a multiple of this, after its noise (an encoder; 0: not rounded)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 74 -->
    <ScalarVariable name="load_time" valueReference="73" description="From this time on, load_mass more sits at the tip (an unannounced payload)" causality="parameter" variability="fixed">
      <Real unit="s" start="1000000000.0"/>
    </ScalarVariable>
    <!-- index 75 -->
    <ScalarVariable name="load_mass" valueReference="74" description="The point mass added at the tip at load_time" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.0" min="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
      <Unknown index="29" dependencies=""/>
      <Unknown index="30" dependencies=""/>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
      <Unknown index="33" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
      <Unknown index="37" dependencies=""/>
      <Unknown index="38" dependencies=""/>
      <Unknown index="39" dependencies=""/>
      <Unknown index="40" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
