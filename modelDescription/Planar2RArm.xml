<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Planar2RArm" guid="{871ce8e7-8b83-0718-8f0d-8efdc59d809b}" description="Rigid two-link planar arm (thesis Section 6.2) with payload, gravity, friction, sensor noise and a contact wall" version="0.1.0" generationTool="mfosc fmu-build" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Planar2RArm" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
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
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1"/>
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
    <ScalarVariable name="tau[1]" valueReference="0" description="Actuator torque, held over each communication step" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="tau[2]" valueReference="1" description="Actuator torque, held over each communication step" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="y[1]" valueReference="2" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="y[2]" valueReference="3" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="y[3]" valueReference="4" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="y[4]" valueReference="5" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="y[5]" valueReference="6" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="y[6]" valueReference="7" description="Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="x_ee[1]" valueReference="8" description="End-effector position in the base frame" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="x_ee[2]" valueReference="9" description="End-effector position in the base frame" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="tau_g[1]" valueReference="10" description="Joint-torque sensor: actuator torque plus gravity, friction and contact torque acting on the joint (= M qddot + C qdot)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="tau_g[2]" valueReference="11" description="Joint-torque sensor: actuator torque plus gravity, friction and contact torque acting on the joint (= M qddot + C qdot)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="f[1]" valueReference="12" description="Contact force exerted by the wall on the end-effector" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="f[2]" valueReference="13" description="Contact force exerted by the wall on the end-effector" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="energy" valueReference="14" description="Kinetic plus potential energy (gravity, and the wall spring while in contact)" causality="output" variability="continuous" initial="calculated">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="link_length[1]" valueReference="15" description="Link lengths" causality="parameter" variability="fixed">
      <Real unit="m" start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="link_length[2]" valueReference="16" description="Link lengths" causality="parameter" variability="fixed">
      <Real unit="m" start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="link_mass[1]" valueReference="17" description="Link masses" causality="parameter" variability="fixed">
      <Real unit="kg" start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="link_mass[2]" valueReference="18" description="Link masses" causality="parameter" variability="fixed">
      <Real unit="kg" start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="com_distance[1]" valueReference="19" description="Distance from each joint to its link&apos;s centre of mass" causality="parameter" variability="fixed">
      <Real unit="m" start="0.5"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="com_distance[2]" valueReference="20" description="Distance from each joint to its link&apos;s centre of mass" causality="parameter" variability="fixed">
      <Real unit="m" start="0.5"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="link_inertia[1]" valueReference="21" description="Link inertia about its centre of mass" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.08333333333333333" min="0.0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="link_inertia[2]" valueReference="22" description="Link inertia about its centre of mass" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.08333333333333333" min="0.0"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="payload_mass" valueReference="23" description="Point mass at the end-effector" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="gravity" valueReference="24" description="Gravity along -y of the base frame (0: off, as in the thesis)" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="viscous_friction[1]" valueReference="25" description="Viscous joint friction" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="viscous_friction[2]" valueReference="26" description="Viscous joint friction" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="coulomb_friction[1]" valueReference="27" description="Coulomb joint friction, smoothed by tanh(qdot / coulomb_velocity)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="coulomb_friction[2]" valueReference="28" description="Coulomb joint friction, smoothed by tanh(qdot / coulomb_velocity)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="coulomb_velocity" valueReference="29" description="Smoothing velocity of the Coulomb friction" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.01" min="0.0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="q_start[1]" valueReference="30" description="Initial joint angles" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.7"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="q_start[2]" valueReference="31" description="Initial joint angles" causality="parameter" variability="fixed">
      <Real unit="rad" start="1.5"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="qdot_start[1]" valueReference="32" description="Initial joint velocities" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="qdot_start[2]" valueReference="33" description="Initial joint velocities" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="max_substep" valueReference="34" description="Largest RK4 substep inside a communication step" causality="parameter" variability="fixed">
      <Real unit="s" start="0.0001" min="0.0"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="noise_std_q" valueReference="35" description="Standard deviation of the Gaussian noise on the measured q" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="noise_std_qdot" valueReference="36" description="Standard deviation of the noise on the measured qdot" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="noise_std_qddot" valueReference="37" description="Standard deviation of the noise on the measured qddot" causality="parameter" variability="fixed">
      <Real unit="rad/s2" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="noise_seed" valueReference="38" description="Seed of the measurement noise" causality="parameter" variability="fixed">
      <Integer start="1" min="0"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="wall_enabled" valueReference="39" description="Contact wall on/off" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="wall_normal[1]" valueReference="40" description="Wall normal, pointing out of the free half-space (normalized)" causality="parameter" variability="fixed">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="wall_normal[2]" valueReference="41" description="Wall normal, pointing out of the free half-space (normalized)" causality="parameter" variability="fixed">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="wall_offset" valueReference="42" description="Wall plane: normal . x = offset" causality="parameter" variability="fixed">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="wall_stiffness" valueReference="43" description="Wall stiffness" causality="parameter" variability="fixed">
      <Real unit="N/m" start="10000.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="wall_damping" valueReference="44" description="Wall damping" causality="parameter" variability="fixed">
      <Real unit="N.s/m" start="50.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="load_time" valueReference="45" description="Time from which link 2 is heavier by load_factor (a load change during the run)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="load_factor" valueReference="46" description="From load_time on, link 2&apos;s mass and inertia are multiplied by this (1: no change; &gt; 0); its centre of mass stays" causality="parameter" variability="fixed">
      <Real start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="wall_time" valueReference="47" description="Time from which the wall (wall_enabled) is there: a first contact during the run, after an excitation in free space" causality="parameter" variability="fixed">
      <Real unit="s" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="encoder_resolution" valueReference="48" description="The measured q is rounded to a multiple of this, after its noise (an encoder; 0: not rounded)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0" min="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
