<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Planar3RPR" guid="{bc2e8496-9074-7912-a087-c5b84038d323}" description="Rigid 3-RPR planar parallel manipulator (thesis Section 5.2) with payload, load change, gravity, joint friction and springs, sensor noise and a contact wall" version="0.1.0" generationTool="mfosc fmu-build" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Planar3RPR" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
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
    <ScalarVariable name="tau[1]" valueReference="0" description="Actuator forces along the prismatic joints (positive lengthens the leg), held over each communication step" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="tau[2]" valueReference="1" description="Actuator forces along the prismatic joints (positive lengthens the leg), held over each communication step" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="tau[3]" valueReference="2" description="Actuator forces along the prismatic joints (positive lengthens the leg), held over each communication step" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="y[1]" valueReference="3" description="Measurement [q_a; qdot_a; qddot_a] of the prismatic joints at the end of the last step; qddot_a under the forces held during it (m, m/s, m/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="y[2]" valueReference="4" description="Measurement [q_a; qdot_a; qddot_a] of the prismatic joints at the end of the last step; qddot_a under the forces held during it (m, m/s, m/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="y[3]" valueReference="5" description="Measurement [q_a; qdot_a; qddot_a] of the prismatic joints at the end of the last step; qddot_a under the forces held during it (m, m/s, m/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="y[4]" valueReference="6" description="Measurement [q_a; qdot_a; qddot_a] of the prismatic joints at the end of the last step; qddot_a under the forces held during it (m, m/s, m/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="y[5]" valueReference="7" description="Measurement [q_a; qdot_a; qddot_a] of the prismatic joints at the end of the last step; qddot_a under the forces held during it (m, m/s, m/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="y[6]" valueReference="8" description="Measurement [q_a; qdot_a; qddot_a] of the prismatic joints at the end of the last step; qddot_a under the forces held during it (m, m/s, m/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="y[7]" valueReference="9" description="Measurement [q_a; qdot_a; qddot_a] of the prismatic joints at the end of the last step; qddot_a under the forces held during it (m, m/s, m/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="y[8]" valueReference="10" description="Measurement [q_a; qdot_a; qddot_a] of the prismatic joints at the end of the last step; qddot_a under the forces held during it (m, m/s, m/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="y[9]" valueReference="11" description="Measurement [q_a; qdot_a; qddot_a] of the prismatic joints at the end of the last step; qddot_a under the forces held during it (m, m/s, m/s2)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="x_ee[1]" valueReference="12" description="Platform pose (p_x, p_y, phi) in the base frame: its centroid E (m) and orientation (rad)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="x_ee[2]" valueReference="13" description="Platform pose (p_x, p_y, phi) in the base frame: its centroid E (m) and orientation (rad)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="x_ee[3]" valueReference="14" description="Platform pose (p_x, p_y, phi) in the base frame: its centroid E (m) and orientation (rad)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="xdot_ee[1]" valueReference="15" description="Platform velocity (m/s, m/s, rad/s)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="xdot_ee[2]" valueReference="16" description="Platform velocity (m/s, m/s, rad/s)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="xdot_ee[3]" valueReference="17" description="Platform velocity (m/s, m/s, rad/s)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="tau_g[1]" valueReference="18" description="Active-joint force sensor: the net generalized force on the prismatic joints, tau_c = J_a^-T (M Xddot + h) (thesis (5.36))" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="tau_g[2]" valueReference="19" description="Active-joint force sensor: the net generalized force on the prismatic joints, tau_c = J_a^-T (M Xddot + h) (thesis (5.36))" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="tau_g[3]" valueReference="20" description="Active-joint force sensor: the net generalized force on the prismatic joints, tau_c = J_a^-T (M Xddot + h) (thesis (5.36))" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="f[1]" valueReference="21" description="Contact wrench of the wall on the platform at E: (f_x, f_y) (N) and the moment about E, 0 (N.m)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="f[2]" valueReference="22" description="Contact wrench of the wall on the platform at E: (f_x, f_y) (N) and the moment about E, 0 (N.m)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="f[3]" valueReference="23" description="Contact wrench of the wall on the platform at E: (f_x, f_y) (N) and the moment about E, 0 (N.m)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="tau_p[1]" valueReference="24" description="Passive-joint torque sensors (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3): damping, friction and spring torques, positive along q_p" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="tau_p[2]" valueReference="25" description="Passive-joint torque sensors (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3): damping, friction and spring torques, positive along q_p" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="tau_p[3]" valueReference="26" description="Passive-joint torque sensors (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3): damping, friction and spring torques, positive along q_p" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="tau_p[4]" valueReference="27" description="Passive-joint torque sensors (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3): damping, friction and spring torques, positive along q_p" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="tau_p[5]" valueReference="28" description="Passive-joint torque sensors (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3): damping, friction and spring torques, positive along q_p" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="tau_p[6]" valueReference="29" description="Passive-joint torque sensors (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3): damping, friction and spring torques, positive along q_p" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="q_p[1]" valueReference="30" description="Passive joint angles (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3); psi in (-pi, pi]" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="q_p[2]" valueReference="31" description="Passive joint angles (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3); psi in (-pi, pi]" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="q_p[3]" valueReference="32" description="Passive joint angles (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3); psi in (-pi, pi]" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="q_p[4]" valueReference="33" description="Passive joint angles (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3); psi in (-pi, pi]" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="q_p[5]" valueReference="34" description="Passive joint angles (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3); psi in (-pi, pi]" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="q_p[6]" valueReference="35" description="Passive joint angles (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3); psi in (-pi, pi]" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="energy" valueReference="36" description="Kinetic plus potential energy (gravity, passive-joint springs, and the wall spring while in contact)" causality="output" variability="continuous" initial="calculated">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="base_x[1]" valueReference="37" description="x of the base revolutes B_k" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="base_x[2]" valueReference="38" description="x of the base revolutes B_k" causality="parameter" variability="fixed">
      <Real unit="m" start="2.0"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="base_x[3]" valueReference="39" description="x of the base revolutes B_k" causality="parameter" variability="fixed">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="base_y[1]" valueReference="40" description="y of the base revolutes B_k" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="base_y[2]" valueReference="41" description="y of the base revolutes B_k" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="base_y[3]" valueReference="42" description="y of the base revolutes B_k" causality="parameter" variability="fixed">
      <Real unit="m" start="1.7320508075688772"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="platform_radius" valueReference="43" description="Distance from E to each platform revolute P_k (&gt; 0)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.4" min="0.0"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="platform_angles[1]" valueReference="44" description="Directions delta_k of the platform revolutes from E in the platform frame: P_k = E + R(phi) platform_radius (cos delta_k, sin delta_k)" causality="parameter" variability="fixed">
      <Real unit="rad" start="4.1887902047863905"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="platform_angles[2]" valueReference="45" description="Directions delta_k of the platform revolutes from E in the platform frame: P_k = E + R(phi) platform_radius (cos delta_k, sin delta_k)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="platform_angles[3]" valueReference="46" description="Directions delta_k of the platform revolutes from E in the platform frame: P_k = E + R(phi) platform_radius (cos delta_k, sin delta_k)" causality="parameter" variability="fixed">
      <Real unit="rad" start="2.0943951023931953"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="cylinder_offset" valueReference="47" description="Leg length at q_a = 0 from B_k to the slider (rho = cylinder_offset + q_a + rod_offset)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.3"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="rod_offset" valueReference="48" description="Leg length at q_a = 0 from the slider to P_k" causality="parameter" variability="fixed">
      <Real unit="m" start="0.2"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="cylinder_mass" valueReference="49" description="Mass of each cylinder (turns with the base revolute)" causality="parameter" variability="fixed">
      <Real unit="kg" start="2.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="cylinder_com" valueReference="50" description="Distance from B_k to the cylinder&apos;s centre of mass along the leg" causality="parameter" variability="fixed">
      <Real unit="m" start="0.15"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="cylinder_inertia" valueReference="51" description="Cylinder inertia about its centre of mass" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.02" min="0.0"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="rod_mass" valueReference="52" description="Mass of each rod (turns with the leg, slides with the prismatic joint)" causality="parameter" variability="fixed">
      <Real unit="kg" start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="rod_com" valueReference="53" description="Distance of the rod&apos;s centre of mass behind P_k along the leg" causality="parameter" variability="fixed">
      <Real unit="m" start="0.15"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="rod_inertia" valueReference="54" description="Rod inertia about its centre of mass" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.01" min="0.0"/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="platform_mass" valueReference="55" description="Platform mass, centre of mass at E (&gt; 0)" causality="parameter" variability="fixed">
      <Real unit="kg" start="3.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="platform_inertia" valueReference="56" description="Platform inertia about E (&gt; 0)" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.08" min="0.0"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="payload_mass" valueReference="57" description="Point mass at E" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="load_time" valueReference="58" description="Time from which the platform, payload included, is heavier by load_factor (a load change during the run)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="load_factor" valueReference="59" description="From load_time on, the platform&apos;s mass and inertia, payload included, are multiplied by this (1: no change; &gt; 0)" causality="parameter" variability="fixed">
      <Real start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="gravity[1]" valueReference="60" description="Gravity in the plane of the base frame ((0, 0): a horizontal machine)" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="gravity[2]" valueReference="61" description="Gravity in the plane of the base frame ((0, 0): a horizontal machine)" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="active_damping" valueReference="62" description="Viscous friction of the prismatic joints: force -active_damping qdot_a" causality="parameter" variability="fixed">
      <Real unit="N.s/m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="passive_damping" valueReference="63" description="Viscous friction of the passive revolutes" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="passive_friction" valueReference="64" description="Coulomb friction of the passive revolutes, smoothed by tanh(qdot_p / coulomb_velocity)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="coulomb_velocity" valueReference="65" description="Smoothing velocity of the Coulomb friction (&gt; 0)" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.01" min="0.0"/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="passive_stiffness" valueReference="66" description="Torsion spring of each passive revolute (N.m/rad), at rest at the start pose" causality="parameter" variability="fixed">
      <Real start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="x_start[1]" valueReference="67" description="Initial platform pose (m, m, rad); default the home pose, the centre of the base" causality="parameter" variability="fixed">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="x_start[2]" valueReference="68" description="Initial platform pose (m, m, rad); default the home pose, the centre of the base" causality="parameter" variability="fixed">
      <Real start="0.5773502691896258"/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="x_start[3]" valueReference="69" description="Initial platform pose (m, m, rad); default the home pose, the centre of the base" causality="parameter" variability="fixed">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="xdot_start[1]" valueReference="70" description="Initial platform velocity (m/s, m/s, rad/s)" causality="parameter" variability="fixed">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="xdot_start[2]" valueReference="71" description="Initial platform velocity (m/s, m/s, rad/s)" causality="parameter" variability="fixed">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="xdot_start[3]" valueReference="72" description="Initial platform velocity (m/s, m/s, rad/s)" causality="parameter" variability="fixed">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 74 -->
    <ScalarVariable name="max_substep" valueReference="73" description="Largest RK4 substep inside a communication step" causality="parameter" variability="fixed">
      <Real unit="s" start="0.0001" min="0.0"/>
    </ScalarVariable>
    <!-- index 75 -->
    <ScalarVariable name="noise_std_q" valueReference="74" description="Standard deviation of the Gaussian noise on the measured q_a" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 76 -->
    <ScalarVariable name="noise_std_qdot" valueReference="75" description="Standard deviation of the noise on the measured qdot_a" causality="parameter" variability="fixed">
      <Real unit="m/s" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 77 -->
    <ScalarVariable name="noise_std_qddot" valueReference="76" description="Standard deviation of the noise on the measured qddot_a" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 78 -->
    <ScalarVariable name="noise_seed" valueReference="77" description="Seed of the measurement noise" causality="parameter" variability="fixed">
      <Integer start="1" min="0"/>
    </ScalarVariable>
    <!-- index 79 -->
    <ScalarVariable name="wall_enabled" valueReference="78" description="Contact wall on/off (it touches the point E)" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 80 -->
    <ScalarVariable name="wall_normal[1]" valueReference="79" description="Wall normal, pointing out of the free half-space (normalized)" causality="parameter" variability="fixed">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 81 -->
    <ScalarVariable name="wall_normal[2]" valueReference="80" description="Wall normal, pointing out of the free half-space (normalized)" causality="parameter" variability="fixed">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 82 -->
    <ScalarVariable name="wall_offset" valueReference="81" description="Wall plane: normal . E = offset" causality="parameter" variability="fixed">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <!-- index 83 -->
    <ScalarVariable name="wall_stiffness" valueReference="82" description="Wall stiffness" causality="parameter" variability="fixed">
      <Real unit="N/m" start="10000.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 84 -->
    <ScalarVariable name="wall_damping" valueReference="83" description="Wall damping" causality="parameter" variability="fixed">
      <Real unit="N.s/m" start="50.0" min="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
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
    </Outputs>
    <InitialUnknowns>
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
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
