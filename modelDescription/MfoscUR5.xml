<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="MfoscUR5" guid="{d32e8a5a-acb8-3292-f388-c3fcb4a33ed7}" description="Model-free operational-space H-infinity control (Saleem 2009) of the 6-joint arm of ur5_robot.urdf (base_link to tool0), the tip&apos;s position as operational space: excites the arm, identifies a subspace predictor, synthesizes the torque" version="0.1.0" generationTool="mfosc fmu-build" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="MfoscUR5" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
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
    <Unit name="N.m/s">
      <BaseUnit kg="1" m="2" s="-3"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Law" description="Control law synthesized at every sample">
      <Enumeration>
        <Item name="hinf" value="1" description="Operational-space H-infinity control (Theorem 3.1)"/>
        <Item name="h2" value="2" description="Operational-space H2 control (Theorem 3.2)"/>
        <Item name="robust" value="3" description="Robust H-infinity control with uncertainty weights (Theorem 3.3)"/>
        <Item name="hybrid" value="4" description="Hybrid force/position control (Theorem 4.1)"/>
        <Item name="impedance" value="5" description="Impedance control (Theorem 4.2)"/>
        <Item name="bias_removal" value="6" description="Bias removal with joint-torque sensors (Proposition 5.1)"/>
        <Item name="parallel" value="7" description="Parallel manipulator control with the passive joints&apos; torques tau_p (Proposition 5.2); parallel manipulators only"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="PredictorMethod" description="Solver of the subspace predictor [Lw Ltau] (2.13)">
      <Enumeration>
        <Item name="pseudo_inverse" value="1" description="Truncated SVD pseudo-inverse of the data (2.13), the reference"/>
        <Item name="qr_svd" value="2" description="QR of the data, then SVD (2.16)-(2.19)"/>
        <Item name="cholesky_svd" value="3" description="Cholesky of the Gram matrix, then SVD (2.20)-(2.24)"/>
        <Item name="rank_deficient_cholesky" value="4" description="Pivoted Cholesky and Courrieu&apos;s pseudo-inverse (Theorem 2.1, 2.27)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="N1Form" description="Forward kinematics matrix N1 of the law (3.6)">
      <Enumeration>
        <Item name="affine" value="1" description="First-order Taylor form F(q_k) + J(q_k) (q - q_k): N1 = [J 0 0; 0 J 0; 0 Jdot J] plus an offset (not in the thesis; tracks)"/>
        <Item name="thesis" value="2" description="F(q)/q_1 in the position block with the q_1 &gt;= 0.1 clamp, as the thesis writes it (3.6), (6.2) (diverges on the 2R arm)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="ReferencePreview" description="Where the law&apos;s known reference over the horizon comes from">
      <Enumeration>
        <Item name="none" value="1" description="None: the reference enters only through the state of W1, as the thesis writes it (3.58)"/>
        <Item name="hold" value="2" description="The current clamped reference (6.7) held over the horizon"/>
        <Item name="extrapolate" value="3" description="Second-order Taylor extrapolation of [x_r; xdot_r; xddot_r] over the horizon, clamped (6.7)"/>
        <Item name="lead" value="4" description="The input r is the reference horizon samples ahead, r(t + horizon sample_time): the controller delays it by as much and uses the samples in between as the exact preview"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="GammaRule" description="Choice of the H-infinity bound gamma">
      <Enumeration>
        <Item name="saddle" value="1" description="gamma_factor x max(gamma_min, sqrt(lambda_max(P))): a true min-max saddle (not in the thesis)"/>
        <Item name="thesis" value="2" description="gamma_factor x gamma_min (3.29): the max-min point, as the thesis writes it"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Sampling" description="When tau_opt is computed, from which inputs, and when it changes">
      <Enumeration>
        <Item name="direct_feedthrough" value="1" description="tau_opt at a communication point is computed from the inputs set at that point (for Gauss-Seidel masters that pass the plant&apos;s output to the controller, then the controller&apos;s to the plant)"/>
        <Item name="one_sample_delay" value="2" description="fmi2DoStep computes the torque of the next sample from the inputs present at its start; outputs change only in fmi2DoStep (any master: Jacobi or Gauss-Seidel)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Damping" description="How the damping factor lambda of the DLS inverse (3.21) is chosen">
      <Enumeration>
        <Item name="fixed" value="1" description="lambda = lambda_fixed at every sample"/>
        <Item name="optimal" value="2" description="Optimal damping (thesis Section 6.3, Theorem 6.1, in the working form of docs/design.md, Optimal damping): the joint velocity the inverse kinematics asks for is held within the game&apos;s worst case |l_wc| + Delta_d, lambda in [lambda_min_allowed, lambda_max_allowed]"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Lifecycle: instantiation, initialization, mode changes, termination"/>
    <Category name="logStatusWarning" description="Messages sent with status fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages sent with status fmi2Discard"/>
    <Category name="logStatusError" description="Messages sent with status fmi2Error"/>
    <Category name="logStatusFatal" description="Messages sent with status fmi2Fatal"/>
    <Category name="logAll" description="Everything, including per-step debug messages"/>
    <Category name="logSample" description="Per-sample diagnostics of the controller (verbose: on only when named in fmi2SetDebugLogging, or with logAll)"/>
    <Category name="logIdentification" description="Predictor refreshes and the rank gate; the identification window at each accepted refresh (verbose, like logSample)"/>
    <Category name="logControl" description="Phase changes: the control law taking over from the excitation"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.01"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="r[1]" valueReference="0" description="Reference in operational space [x_r; xdot_r; xddot_r] (m, m/s, m/s2)" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="r[2]" valueReference="1" description="Reference in operational space [x_r; xdot_r; xddot_r] (m, m/s, m/s2)" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="r[3]" valueReference="2" description="Reference in operational space [x_r; xdot_r; xddot_r] (m, m/s, m/s2)" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="r[4]" valueReference="3" description="Reference in operational space [x_r; xdot_r; xddot_r] (m, m/s, m/s2)" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="r[5]" valueReference="4" description="Reference in operational space [x_r; xdot_r; xddot_r] (m, m/s, m/s2)" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="r[6]" valueReference="5" description="Reference in operational space [x_r; xdot_r; xddot_r] (m, m/s, m/s2)" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="r[7]" valueReference="6" description="Reference in operational space [x_r; xdot_r; xddot_r] (m, m/s, m/s2)" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="r[8]" valueReference="7" description="Reference in operational space [x_r; xdot_r; xddot_r] (m, m/s, m/s2)" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="r[9]" valueReference="8" description="Reference in operational space [x_r; xdot_r; xddot_r] (m, m/s, m/s2)" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="y[1]" valueReference="9" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="y[2]" valueReference="10" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="y[3]" valueReference="11" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="y[4]" valueReference="12" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="y[5]" valueReference="13" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="y[6]" valueReference="14" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="y[7]" valueReference="15" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="y[8]" valueReference="16" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="y[9]" valueReference="17" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="y[10]" valueReference="18" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="y[11]" valueReference="19" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="y[12]" valueReference="20" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="y[13]" valueReference="21" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="y[14]" valueReference="22" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="y[15]" valueReference="23" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="y[16]" valueReference="24" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="y[17]" valueReference="25" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="y[18]" valueReference="26" description="Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="tau_g[1]" valueReference="27" description="Joint-torque sensor readings; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="tau_g[2]" valueReference="28" description="Joint-torque sensor readings; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="tau_g[3]" valueReference="29" description="Joint-torque sensor readings; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="tau_g[4]" valueReference="30" description="Joint-torque sensor readings; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="tau_g[5]" valueReference="31" description="Joint-torque sensor readings; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="tau_g[6]" valueReference="32" description="Joint-torque sensor readings; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="f[1]" valueReference="33" description="Measured contact force: the force the environment exerts on the end-effector (the plant&apos;s f); the laws use f_e = -f" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="f[2]" valueReference="34" description="Measured contact force: the force the environment exerts on the end-effector (the plant&apos;s f); the laws use f_e = -f" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="f[3]" valueReference="35" description="Measured contact force: the force the environment exerts on the end-effector (the plant&apos;s f); the laws use f_e = -f" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="tau_opt[1]" valueReference="36" description="Torque command to hold until the next communication point, saturated at tau_max (sampling: when it is computed); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="tau_opt[2]" valueReference="37" description="Torque command to hold until the next communication point, saturated at tau_max (sampling: when it is computed); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="tau_opt[3]" valueReference="38" description="Torque command to hold until the next communication point, saturated at tau_max (sampling: when it is computed); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="tau_opt[4]" valueReference="39" description="Torque command to hold until the next communication point, saturated at tau_max (sampling: when it is computed); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="tau_opt[5]" valueReference="40" description="Torque command to hold until the next communication point, saturated at tau_max (sampling: when it is computed); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="tau_opt[6]" valueReference="41" description="Torque command to hold until the next communication point, saturated at tau_max (sampling: when it is computed); joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="lambda" valueReference="42" description="Damping factor of the DLS inverse kinematics at this sample: lambda_fixed, or the optimal damping&apos;s" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="mode" valueReference="43" description="0: excitation, 1: control, 2: the law failed at this sample and the joint hold holds the arm, 3: the FMU refused the last step or the initialization (fmi2Error, logged; tau_opt stays the torque published before) or failed (error state; tau_opt is 0)" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="gamma" valueReference="44" description="H-infinity bound used at this sample (0 in excitation)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="gamma_min" valueReference="45" description="Smallest achievable gamma at this sample (3.29) (0 in excitation)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="rank" valueReference="46" description="Numerical rank of the identification data (0 until the window is full)" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="y_pred[1]" valueReference="47" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="y_pred[2]" valueReference="48" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="y_pred[3]" valueReference="49" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="y_pred[4]" valueReference="50" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="y_pred[5]" valueReference="51" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="y_pred[6]" valueReference="52" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="y_pred[7]" valueReference="53" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="y_pred[8]" valueReference="54" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="y_pred[9]" valueReference="55" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="y_pred[10]" valueReference="56" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="y_pred[11]" valueReference="57" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="y_pred[12]" valueReference="58" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="y_pred[13]" valueReference="59" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="y_pred[14]" valueReference="60" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="y_pred[15]" valueReference="61" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="y_pred[16]" valueReference="62" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="y_pred[17]" valueReference="63" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="y_pred[18]" valueReference="64" description="One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="x[1]" valueReference="65" description="Operational state [x; xdot; xddot] of the arm computed from y (m, m/s, m/s2)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="x[2]" valueReference="66" description="Operational state [x; xdot; xddot] of the arm computed from y (m, m/s, m/s2)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="x[3]" valueReference="67" description="Operational state [x; xdot; xddot] of the arm computed from y (m, m/s, m/s2)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="x[4]" valueReference="68" description="Operational state [x; xdot; xddot] of the arm computed from y (m, m/s, m/s2)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="x[5]" valueReference="69" description="Operational state [x; xdot; xddot] of the arm computed from y (m, m/s, m/s2)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="x[6]" valueReference="70" description="Operational state [x; xdot; xddot] of the arm computed from y (m, m/s, m/s2)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="x[7]" valueReference="71" description="Operational state [x; xdot; xddot] of the arm computed from y (m, m/s, m/s2)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="x[8]" valueReference="72" description="Operational state [x; xdot; xddot] of the arm computed from y (m, m/s, m/s2)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 74 -->
    <ScalarVariable name="x[9]" valueReference="73" description="Operational state [x; xdot; xddot] of the arm computed from y (m, m/s, m/s2)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 75 -->
    <ScalarVariable name="prediction_error" valueReference="74" description="Norm of the last y minus the prediction made for it (0 until a predictor exists)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 76 -->
    <ScalarVariable name="sample_time" valueReference="75" description="Controller sample time; communication steps must be whole multiples of it" causality="parameter" variability="fixed">
      <Real unit="s" start="0.01" min="0.0"/>
    </ScalarVariable>
    <!-- index 77 -->
    <ScalarVariable name="horizon" valueReference="76" description="Prediction horizon i (block rows of the Hankel matrices)" causality="parameter" variability="fixed">
      <Integer start="10" min="1" max="100"/>
    </ScalarVariable>
    <!-- index 78 -->
    <ScalarVariable name="window" valueReference="77" description="Identification window j (columns of the Hankel matrices), j x sample_time seconds of data: a shorter window forgets a load change sooner (docs/results.md, The window length)" causality="parameter" variability="fixed">
      <Integer start="500" min="1" max="100000"/>
    </ScalarVariable>
    <!-- index 79 -->
    <ScalarVariable name="excitation_time" valueReference="78" description="Length of the excitation phase (PRBS, then settling)" causality="parameter" variability="fixed">
      <Real unit="s" start="11.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 80 -->
    <ScalarVariable name="excitation_amplitude[1]" valueReference="79" description="PRBS amplitude per joint; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="N.m" start="8.49678392918991" min="0.0"/>
    </ScalarVariable>
    <!-- index 81 -->
    <ScalarVariable name="excitation_amplitude[2]" valueReference="80" description="PRBS amplitude per joint; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="N.m" start="13.610809682919756" min="0.0"/>
    </ScalarVariable>
    <!-- index 82 -->
    <ScalarVariable name="excitation_amplitude[3]" valueReference="81" description="PRBS amplitude per joint; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="N.m" start="4.250100788946906" min="0.0"/>
    </ScalarVariable>
    <!-- index 83 -->
    <ScalarVariable name="excitation_amplitude[4]" valueReference="82" description="PRBS amplitude per joint; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="N.m" start="1.2058265468757503" min="0.0"/>
    </ScalarVariable>
    <!-- index 84 -->
    <ScalarVariable name="excitation_amplitude[5]" valueReference="83" description="PRBS amplitude per joint; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="N.m" start="1.2662100000000012" min="0.0"/>
    </ScalarVariable>
    <!-- index 85 -->
    <ScalarVariable name="excitation_amplitude[6]" valueReference="84" description="PRBS amplitude per joint; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.08568236572700005" min="0.0"/>
    </ScalarVariable>
    <!-- index 86 -->
    <ScalarVariable name="excitation_seed" valueReference="85" description="Seed of the PRBS" causality="parameter" variability="fixed">
      <Integer start="1" min="0"/>
    </ScalarVariable>
    <!-- index 87 -->
    <ScalarVariable name="excitation_hold" valueReference="86" description="Time the PRBS holds each level (rounded to whole samples)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.05" min="0.0"/>
    </ScalarVariable>
    <!-- index 88 -->
    <ScalarVariable name="settle_time" valueReference="87" description="Final part of the excitation with the PRBS off and the stiffer settle gains, so that control starts at rest" causality="parameter" variability="fixed">
      <Real unit="s" start="3.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 89 -->
    <ScalarVariable name="taper_time" valueReference="88" description="Ramp of the PRBS amplitude down to zero, and of the hold gains up to the settle gains" causality="parameter" variability="fixed">
      <Real unit="s" start="0.5" min="0.0"/>
    </ScalarVariable>
    <!-- index 90 -->
    <ScalarVariable name="joint_hold" valueReference="89" description="Add the joint-space hold kp (q0 - q) - kd qdot to the excitation (keeps the arm near q0)" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 91 -->
    <ScalarVariable name="hold_gains[1]" valueReference="90" description="[kp (N m/rad), kd (N m s/rad)] of the hold during the PRBS" causality="parameter" variability="fixed">
      <Real start="25.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 92 -->
    <ScalarVariable name="hold_gains[2]" valueReference="91" description="[kp (N m/rad), kd (N m s/rad)] of the hold during the PRBS" causality="parameter" variability="fixed">
      <Real start="10.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 93 -->
    <ScalarVariable name="settle_gains[1]" valueReference="92" description="[kp (N m/rad), kd (N m s/rad)] of the hold while settling" causality="parameter" variability="fixed">
      <Real start="100.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 94 -->
    <ScalarVariable name="settle_gains[2]" valueReference="93" description="[kp (N m/rad), kd (N m s/rad)] of the hold while settling" causality="parameter" variability="fixed">
      <Real start="20.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 95 -->
    <ScalarVariable name="tau_max[1]" valueReference="94" description="Actuator torque limits per joint; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="N.m" start="150.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 96 -->
    <ScalarVariable name="tau_max[2]" valueReference="95" description="Actuator torque limits per joint; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="N.m" start="150.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 97 -->
    <ScalarVariable name="tau_max[3]" valueReference="96" description="Actuator torque limits per joint; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="N.m" start="150.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 98 -->
    <ScalarVariable name="tau_max[4]" valueReference="97" description="Actuator torque limits per joint; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="N.m" start="28.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 99 -->
    <ScalarVariable name="tau_max[5]" valueReference="98" description="Actuator torque limits per joint; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="N.m" start="28.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 100 -->
    <ScalarVariable name="tau_max[6]" valueReference="99" description="Actuator torque limits per joint; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real unit="N.m" start="28.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 101 -->
    <ScalarVariable name="law" valueReference="100" description="Control law after the excitation phase" causality="parameter" variability="fixed">
      <Enumeration declaredType="Law" start="1"/>
    </ScalarVariable>
    <!-- index 102 -->
    <ScalarVariable name="gamma_factor" valueReference="101" description="gamma = gamma_factor x max(gamma_min, sqrt(lambda_max(P)))" causality="parameter" variability="fixed">
      <Real start="1.1" min="1.0"/>
    </ScalarVariable>
    <!-- index 103 -->
    <ScalarVariable name="lambda_fixed" valueReference="102" description="Damping factor lambda of the DLS inverse (3.21)" causality="parameter" variability="fixed">
      <Real start="5.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 104 -->
    <ScalarVariable name="d_max" valueReference="103" description="Largest step of the clamped reference (3.12), (6.7)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.05" min="0.0"/>
    </ScalarVariable>
    <!-- index 105 -->
    <ScalarVariable name="w1_position[1]" valueReference="104" description="Error weight W1 on the position rows: [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole)" causality="parameter" variability="fixed">
      <Real start="100000.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 106 -->
    <ScalarVariable name="w1_position[2]" valueReference="105" description="Error weight W1 on the position rows: [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole)" causality="parameter" variability="fixed">
      <Real start="12.566370614359172" min="0.0"/>
    </ScalarVariable>
    <!-- index 107 -->
    <ScalarVariable name="w1_position[3]" valueReference="106" description="Error weight W1 on the position rows: [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole)" causality="parameter" variability="fixed">
      <Real start="0.5" min="0.0"/>
    </ScalarVariable>
    <!-- index 108 -->
    <ScalarVariable name="w1_velocity_gain" valueReference="107" description="Error weight W1 on the velocity rows (constant)" causality="parameter" variability="fixed">
      <Real start="300.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 109 -->
    <ScalarVariable name="w1_acceleration_gain" valueReference="108" description="Error weight W1 on the acceleration rows (constant)" causality="parameter" variability="fixed">
      <Real start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 110 -->
    <ScalarVariable name="w2[1]" valueReference="109" description="Torque weight W2 per joint: [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole)" causality="parameter" variability="fixed">
      <Real start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 111 -->
    <ScalarVariable name="w2[2]" valueReference="110" description="Torque weight W2 per joint: [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole)" causality="parameter" variability="fixed">
      <Real start="6.283185307179586" min="0.0"/>
    </ScalarVariable>
    <!-- index 112 -->
    <ScalarVariable name="w2[3]" valueReference="111" description="Torque weight W2 per joint: [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole)" causality="parameter" variability="fixed">
      <Real start="125.66370614359172" min="0.0"/>
    </ScalarVariable>
    <!-- index 113 -->
    <ScalarVariable name="predictor_method" valueReference="112" description="Solver of the subspace predictor" causality="parameter" variability="fixed">
      <Enumeration declaredType="PredictorMethod" start="4"/>
    </ScalarVariable>
    <!-- index 114 -->
    <ScalarVariable name="predictor_period" valueReference="113" description="Samples between predictor refreshes" causality="parameter" variability="fixed">
      <Integer start="1" min="1" max="10000000"/>
    </ScalarVariable>
    <!-- index 115 -->
    <ScalarVariable name="min_rank" valueReference="114" description="Rank gate: a new predictor replaces the current one only if the data&apos;s numerical rank is at least this (0: 2 horizon n + 2 n)" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="1000"/>
    </ScalarVariable>
    <!-- index 116 -->
    <ScalarVariable name="rank_tolerance" valueReference="115" description="Numerical rank: singular values of the row-scaled data above rank_tolerance x the largest count" causality="parameter" variability="fixed">
      <Real start="1e-7" min="0.0"/>
    </ScalarVariable>
    <!-- index 117 -->
    <ScalarVariable name="gram_rebuild_period" valueReference="116" description="Rebuild the Gram matrix from scratch every this many samples (0: never), bounding the drift of its update" causality="parameter" variability="fixed">
      <Integer start="1000" min="0" max="10000000"/>
    </ScalarVariable>
    <!-- index 118 -->
    <ScalarVariable name="tracking_error" valueReference="117" description="Distance |x_r - x| between the reference position and the end-effector position computed from y" causality="output" variability="discrete" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 119 -->
    <ScalarVariable name="alarm" valueReference="118" description="Alarm flags: +1 torque saturated longer than alarm_saturation_time, +2 tracking_error above alarm_error (both in control), +4 the FMU refused the last step or the initialization, or failed (0: none)" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- index 120 -->
    <ScalarVariable name="n1_form" valueReference="119" description="Forward kinematics matrix N1 of the law" causality="parameter" variability="fixed">
      <Enumeration declaredType="N1Form" start="1"/>
    </ScalarVariable>
    <!-- index 121 -->
    <ScalarVariable name="reference_preview" valueReference="120" description="Known reference over the horizon in the law&apos;s cost" causality="parameter" variability="fixed">
      <Enumeration declaredType="ReferencePreview" start="3"/>
    </ScalarVariable>
    <!-- index 122 -->
    <ScalarVariable name="gamma_rule" valueReference="121" description="Choice of gamma for the H-infinity law" causality="parameter" variability="fixed">
      <Enumeration declaredType="GammaRule" start="1"/>
    </ScalarVariable>
    <!-- index 123 -->
    <ScalarVariable name="alarm_saturation_time" valueReference="122" description="Raise alarm +1 when the torque has been saturated for longer than this" causality="parameter" variability="fixed">
      <Real unit="s" start="0.5" min="0.0"/>
    </ScalarVariable>
    <!-- index 124 -->
    <ScalarVariable name="alarm_error" valueReference="123" description="Raise alarm +2 when tracking_error exceeds this" causality="parameter" variability="fixed">
      <Real unit="m" start="0.3" min="0.0"/>
    </ScalarVariable>
    <!-- index 125 -->
    <ScalarVariable name="w1_sample_time_scaling" valueReference="124" description="Multiply the gains of w1_position and w1_velocity_gain by 0.01 s / sample_time (the weights are designed for 10 ms; measured to track at 10 ms and 1 ms)" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 126 -->
    <ScalarVariable name="dither" valueReference="125" description="Persistent excitation in control: the PRBS continues at this fraction of excitation_amplitude, added to the law&apos;s torque (0: off)" causality="parameter" variability="fixed">
      <Real start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 127 -->
    <ScalarVariable name="w3[1]" valueReference="126" description="Robust law: torque weight W3 per joint, [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole) (zero = pole: a constant)" causality="parameter" variability="fixed">
      <Real start="0.1" min="0.0"/>
    </ScalarVariable>
    <!-- index 128 -->
    <ScalarVariable name="w3[2]" valueReference="127" description="Robust law: torque weight W3 per joint, [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole) (zero = pole: a constant)" causality="parameter" variability="fixed">
      <Real start="6.283185307179586" min="0.0"/>
    </ScalarVariable>
    <!-- index 129 -->
    <ScalarVariable name="w3[3]" valueReference="128" description="Robust law: torque weight W3 per joint, [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole) (zero = pole: a constant)" causality="parameter" variability="fixed">
      <Real start="6.283185307179586" min="0.0"/>
    </ScalarVariable>
    <!-- index 130 -->
    <ScalarVariable name="w4_gains[1]" valueReference="129" description="Robust law: uncertainty weight W4 on the q, qdot, qddot rows of y (constants; rad, rad/s, rad/s2 per unit of s)" causality="parameter" variability="fixed">
      <Real start="1e-5" min="0.0"/>
    </ScalarVariable>
    <!-- index 131 -->
    <ScalarVariable name="w4_gains[2]" valueReference="130" description="Robust law: uncertainty weight W4 on the q, qdot, qddot rows of y (constants; rad, rad/s, rad/s2 per unit of s)" causality="parameter" variability="fixed">
      <Real start="0.001" min="0.0"/>
    </ScalarVariable>
    <!-- index 132 -->
    <ScalarVariable name="w4_gains[3]" valueReference="131" description="Robust law: uncertainty weight W4 on the q, qdot, qddot rows of y (constants; rad, rad/s, rad/s2 per unit of s)" causality="parameter" variability="fixed">
      <Real start="0.1" min="0.0"/>
    </ScalarVariable>
    <!-- index 133 -->
    <ScalarVariable name="f_desired[1]" valueReference="132" description="Hybrid law: the force f_d the end-effector should exert on the environment (4.1)" causality="parameter" variability="fixed">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- index 134 -->
    <ScalarVariable name="f_desired[2]" valueReference="133" description="Hybrid law: the force f_d the end-effector should exert on the environment (4.1)" causality="parameter" variability="fixed">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- index 135 -->
    <ScalarVariable name="f_desired[3]" valueReference="134" description="Hybrid law: the force f_d the end-effector should exert on the environment (4.1)" causality="parameter" variability="fixed">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- index 136 -->
    <ScalarVariable name="force_scale" valueReference="135" description="alpha of Theorem 4.3 / Corollary 4.2: scale of the measured force (hybrid, impedance); &gt; 0" causality="parameter" variability="fixed">
      <Real start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 137 -->
    <ScalarVariable name="reference_scale" valueReference="136" description="beta of Corollary 4.1: scale of the reference before the law sees it; &gt; 0" causality="parameter" variability="fixed">
      <Real start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 138 -->
    <ScalarVariable name="bias_removal" valueReference="137" description="Joint-torque feedback (Proposition 5.1) on top of hinf or h2: W2 fed tau_g (5.7), tau_g - tau known in the torque weight; implied by law = bias_removal; refused with impedance, robust and hybrid" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 139 -->
    <ScalarVariable name="reference_offset[1]" valueReference="138" description="What the force loop of the hybrid and impedance laws adds to the reference position the law tracks (0 otherwise)" causality="output" variability="discrete" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 140 -->
    <ScalarVariable name="reference_offset[2]" valueReference="139" description="What the force loop of the hybrid and impedance laws adds to the reference position the law tracks (0 otherwise)" causality="output" variability="discrete" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 141 -->
    <ScalarVariable name="reference_offset[3]" valueReference="140" description="What the force loop of the hybrid and impedance laws adds to the reference position the law tracks (0 otherwise)" causality="output" variability="discrete" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 142 -->
    <ScalarVariable name="force_loop" valueReference="141" description="Hybrid and impedance: move the reference by the measured force (hybrid: the force settles at f_desired; impedance: the arm yields with impedance_stiffness); false: the thesis&apos; laws as written, which are position control" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 143 -->
    <ScalarVariable name="admittance_damping" valueReference="142" description="B of the force loop: the reference moves at (force error) / B; keep wall stiffness x sample_time / B below 1; &gt; 0" causality="parameter" variability="fixed">
      <Real unit="N.s/m" start="500.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 144 -->
    <ScalarVariable name="impedance_stiffness" valueReference="143" description="K of the impedance force loop: the end-effector&apos;s apparent stiffness against the environment" causality="parameter" variability="fixed">
      <Real unit="N/m" start="300.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 145 -->
    <ScalarVariable name="sampling" valueReference="144" description="When tau_opt is computed (docs/sampling.md): one_sample_delay for any master, direct_feedthrough for Gauss-Seidel masters" causality="parameter" variability="fixed">
      <Enumeration declaredType="Sampling" start="2"/>
    </ScalarVariable>
    <!-- index 146 -->
    <ScalarVariable name="tau_recorded[1]" valueReference="145" description="The torque the controller recorded as applied over the last communication step (what its identification data pair with the y that follows)" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 147 -->
    <ScalarVariable name="tau_recorded[2]" valueReference="146" description="The torque the controller recorded as applied over the last communication step (what its identification data pair with the y that follows)" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 148 -->
    <ScalarVariable name="tau_recorded[3]" valueReference="147" description="The torque the controller recorded as applied over the last communication step (what its identification data pair with the y that follows)" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 149 -->
    <ScalarVariable name="tau_recorded[4]" valueReference="148" description="The torque the controller recorded as applied over the last communication step (what its identification data pair with the y that follows)" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 150 -->
    <ScalarVariable name="tau_recorded[5]" valueReference="149" description="The torque the controller recorded as applied over the last communication step (what its identification data pair with the y that follows)" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 151 -->
    <ScalarVariable name="tau_recorded[6]" valueReference="150" description="The torque the controller recorded as applied over the last communication step (what its identification data pair with the y that follows)" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 152 -->
    <ScalarVariable name="law_code" valueReference="151" description="law as an Integer, for masters that do not set Enumerations (libcosim): 0 = as law says; otherwise hinf=1, h2=2, robust=3, hybrid=4, impedance=5, bias_removal=6, parallel=7 (when law is also set away from its default, the two must agree)" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="7"/>
    </ScalarVariable>
    <!-- index 153 -->
    <ScalarVariable name="predictor_method_code" valueReference="152" description="predictor_method as an Integer, for masters that do not set Enumerations (libcosim): 0 = as predictor_method says; otherwise pseudo_inverse=1, qr_svd=2, cholesky_svd=3, rank_deficient_cholesky=4 (when predictor_method is also set away from its default, the two must agree)" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="4"/>
    </ScalarVariable>
    <!-- index 154 -->
    <ScalarVariable name="n1_form_code" valueReference="153" description="n1_form as an Integer, for masters that do not set Enumerations (libcosim): 0 = as n1_form says; otherwise affine=1, thesis=2 (when n1_form is also set away from its default, the two must agree)" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="2"/>
    </ScalarVariable>
    <!-- index 155 -->
    <ScalarVariable name="reference_preview_code" valueReference="154" description="reference_preview as an Integer, for masters that do not set Enumerations (libcosim): 0 = as reference_preview says; otherwise none=1, hold=2, extrapolate=3, lead=4 (when reference_preview is also set away from its default, the two must agree)" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="4"/>
    </ScalarVariable>
    <!-- index 156 -->
    <ScalarVariable name="gamma_rule_code" valueReference="155" description="gamma_rule as an Integer, for masters that do not set Enumerations (libcosim): 0 = as gamma_rule says; otherwise saddle=1, thesis=2 (when gamma_rule is also set away from its default, the two must agree)" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="2"/>
    </ScalarVariable>
    <!-- index 157 -->
    <ScalarVariable name="sampling_code" valueReference="156" description="sampling as an Integer, for masters that do not set Enumerations (libcosim): 0 = as sampling says; otherwise direct_feedthrough=1, one_sample_delay=2 (when sampling is also set away from its default, the two must agree)" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="2"/>
    </ScalarVariable>
    <!-- index 158 -->
    <ScalarVariable name="hold_gain_scale[1]" valueReference="157" description="Per-joint factor of hold_gains and settle_gains: a light wrist joint needs a hold in proportion to its inertia (the diagonal of M(q0), say); &gt; 0; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real start="1.699356785837982" min="0.0"/>
    </ScalarVariable>
    <!-- index 159 -->
    <ScalarVariable name="hold_gain_scale[2]" valueReference="158" description="Per-joint factor of hold_gains and settle_gains: a light wrist joint needs a hold in proportion to its inertia (the diagonal of M(q0), say); &gt; 0; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real start="2.722161936583951" min="0.0"/>
    </ScalarVariable>
    <!-- index 160 -->
    <ScalarVariable name="hold_gain_scale[3]" valueReference="159" description="Per-joint factor of hold_gains and settle_gains: a light wrist joint needs a hold in proportion to its inertia (the diagonal of M(q0), say); &gt; 0; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real start="0.8500201577893811" min="0.0"/>
    </ScalarVariable>
    <!-- index 161 -->
    <ScalarVariable name="hold_gain_scale[4]" valueReference="160" description="Per-joint factor of hold_gains and settle_gains: a light wrist joint needs a hold in proportion to its inertia (the diagonal of M(q0), say); &gt; 0; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real start="0.24116530937515007" min="0.0"/>
    </ScalarVariable>
    <!-- index 162 -->
    <ScalarVariable name="hold_gain_scale[5]" valueReference="161" description="Per-joint factor of hold_gains and settle_gains: a light wrist joint needs a hold in proportion to its inertia (the diagonal of M(q0), say); &gt; 0; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real start="0.25324200000000024" min="0.0"/>
    </ScalarVariable>
    <!-- index 163 -->
    <ScalarVariable name="hold_gain_scale[6]" valueReference="162" description="Per-joint factor of hold_gains and settle_gains: a light wrist joint needs a hold in proportion to its inertia (the diagonal of M(q0), say); &gt; 0; joints: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint" causality="parameter" variability="fixed">
      <Real start="0.01713647314540001" min="0.0"/>
    </ScalarVariable>
    <!-- index 164 -->
    <ScalarVariable name="refresh_in_control" valueReference="163" description="Refresh the predictor in control as well, every predictor_period samples (false: the predictor of the excitation&apos;s PRBS data is kept: the data of calm tracking are poorer, docs/robots.md)" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 165 -->
    <ScalarVariable name="posture_gains[1]" valueReference="164" description="Posture term of a redundant arm (n &gt; l, hinf and h2): [kq, kqd] of z3 = Kn (y_ref - yhat), the weights of the null-space motion&apos;s q and qdot against the excitation&apos;s q0 (docs/design.md, Redundancy); unused when n = l" causality="parameter" variability="fixed">
      <Real start="100.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 166 -->
    <ScalarVariable name="posture_gains[2]" valueReference="165" description="Posture term of a redundant arm (n &gt; l, hinf and h2): [kq, kqd] of z3 = Kn (y_ref - yhat), the weights of the null-space motion&apos;s q and qdot against the excitation&apos;s q0 (docs/design.md, Redundancy); unused when n = l" causality="parameter" variability="fixed">
      <Real start="10.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 167 -->
    <ScalarVariable name="damping" valueReference="166" description="Damping of the DLS inverse: fixed (lambda_fixed) or optimal (Theorem 6.1)" causality="parameter" variability="fixed">
      <Enumeration declaredType="Damping" start="1"/>
    </ScalarVariable>
    <!-- index 168 -->
    <ScalarVariable name="damping_code" valueReference="167" description="damping as an Integer, for masters that do not set Enumerations (libcosim): 0 = as damping says; otherwise fixed=1, optimal=2 (when damping is also set away from its default, the two must agree)" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="2"/>
    </ScalarVariable>
    <!-- index 169 -->
    <ScalarVariable name="delta_d" valueReference="168" description="Delta_d of (6.12), optimal damping: the joint speed per joint the inverse kinematics may ask for beyond the worst case l_wc; &gt; 0" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 170 -->
    <ScalarVariable name="damping_w3_gain" valueReference="169" description="W3 of Theorem 6.1 (constant, every joint): the weight of the joint-velocity output z3 = H3 (l - qdot)" causality="parameter" variability="fixed">
      <Real start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 171 -->
    <ScalarVariable name="lambda_min_allowed" valueReference="170" description="Smallest lambda optimal damping may choose (&gt; 0); lambda_fixed is the first sample&apos;s, clamped to the range" causality="parameter" variability="fixed">
      <Real start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 172 -->
    <ScalarVariable name="lambda_max_allowed" valueReference="171" description="Largest lambda optimal damping may choose (&gt;= lambda_min_allowed)" causality="parameter" variability="fixed">
      <Real start="10.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 173 -->
    <ScalarVariable name="change_threshold" valueReference="172" description="A change of the arm (a payload, a contact) is detected when prediction_error exceeds this multiple of its running RMS; the predictor is then held until the window holds only later samples (docs/design.md, Sudden changes); 0: never (with change_after_calm false as well, the predictor is refreshed as the thesis has it)" causality="parameter" variability="fixed">
      <Real start="10.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 174 -->
    <ScalarVariable name="change_memory" valueReference="173" description="Time constant of the running RMS of prediction_error that change_threshold compares with; &gt; 0" causality="parameter" variability="fixed">
      <Real unit="s" start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 175 -->
    <ScalarVariable name="change_dither" valueReference="174" description="Dither while a detected change holds the predictor, a fraction of excitation_amplitude as dither (the larger of the two applies)" causality="parameter" variability="fixed">
      <Real start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 176 -->
    <ScalarVariable name="change_gamma_factor" valueReference="175" description="gamma_factor while a detected change holds the predictor (the larger of the two applies): the held predictor is stale, its law needs the margin" causality="parameter" variability="fixed">
      <Real start="2.0" min="1.0"/>
    </ScalarVariable>
    <!-- index 177 -->
    <ScalarVariable name="torque_rate_limit" valueReference="176" description="In control the torque of each joint changes by at most this per second (0: no limit); logged when it starts to act (docs/design.md, Sudden changes)" causality="parameter" variability="fixed">
      <Real unit="N.m/s" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 178 -->
    <ScalarVariable name="change_contact_force" valueReference="177" description="A measured force f above this (any coordinate) is a contact, and change_threshold detects nothing in contact (the interaction laws and the refreshed predictor take it)" causality="parameter" variability="fixed">
      <Real unit="N" start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 179 -->
    <ScalarVariable name="change_at_contact" valueReference="178" description="The start of a contact (a measured force above change_contact_force after a control sample without one) is a change: the excitation&apos;s predictor is reinstated and held as after change_threshold (docs/results.md, Sudden changes on a family of arms: it holds two more arms at 10 ms and costs a third at 1 ms)" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 180 -->
    <ScalarVariable name="ridge" valueReference="179" description="Ridge term of the predictor&apos;s least squares (not in the thesis): ridge x window added to the diagonal of the row-scaled Gram matrix, rank_deficient_cholesky only; every window then has full rank, so use it with refresh_in_control = false (docs/design.md, A ridge on the predictor)" causality="parameter" variability="fixed">
      <Real start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 181 -->
    <ScalarVariable name="differenced_velocity" valueReference="180" description="Take qdot as the backward difference of q over the sample, (q_k - q_k-1) / sample_time, for an arm whose drives report q only; the y input&apos;s qdot is ignored (docs/design.md, Measured and differenced y)" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 182 -->
    <ScalarVariable name="differenced_acceleration" valueReference="181" description="Take qddot as the backward difference of qdot (the measured one, or the differenced one with differenced_velocity), for an arm that does not measure qddot; the y input&apos;s qddot is ignored" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 183 -->
    <ScalarVariable name="change_detected" valueReference="182" description="A change was detected within the last window: the predictor is held, not refreshed (change_threshold)" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <!-- index 184 -->
    <ScalarVariable name="predictor_age" valueReference="183" description="Time since the current predictor passed the rank gate (0 before the first)" causality="output" variability="discrete" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 185 -->
    <ScalarVariable name="change_after_calm" valueReference="184" description="In control, after the rank gate rejected every window for a whole window (calm tracking), a window it would accept is a change: that predictor is discarded and the current one held as after change_threshold (docs/design.md, Sudden changes)" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 186 -->
    <ScalarVariable name="report_gamma_min" valueReference="185" description="Compute gamma_min (3.29) at every sample and output it. false: only where it sets gamma (gamma_rule = thesis), and gamma_min outputs 0; the torque is the same (under the saddle rule gamma is gamma_factor x sqrt(lambda_max(P))), a sample of the hinf, h2 and parallel laws saves its Schur-complement Lanczos run and a Cholesky factor (docs/parallel.md, Per-sample cost)" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 187 -->
    <ScalarVariable name="lanczos_warm_start" valueReference="186" description="The Lanczos runs of the gamma bounds of the hinf, h2 and parallel laws start from the previous sample&apos;s Ritz vectors (part of the FMU state) instead of a fixed vector: fewer steps (13 and 10 instead of 21 and 17 on the 3-RPR at horizon 20), the same bounds to about 1e-14 but not the same bits (docs/parallel.md, Per-sample cost)" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 188 -->
    <ScalarVariable name="difference_span" valueReference="187" description="Samples m the differences of differenced_velocity and differenced_acceleration span: qdot_k = (q_k - q_k-m) / (m sample_time), qddot likewise; the encoder&apos;s noise falls by m in qdot and m^2 in qddot, at a lag of m/2 and m samples (at 1 ms, 10 gives the noise of 10 ms) (docs/results.md, Sensor noise)" causality="parameter" variability="fixed">
      <Integer start="1" min="1" max="100"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="37" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="38" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="39" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="40" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="41" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="42" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="43" dependencies=""/>
      <Unknown index="44" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="45" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="46" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="47" dependencies=""/>
      <Unknown index="48" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="49" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="50" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="51" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="52" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="53" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="54" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="55" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="56" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="57" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="58" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="59" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="60" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="61" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="62" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="63" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="64" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="65" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="66" dependencies="10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27"/>
      <Unknown index="67" dependencies="10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27"/>
      <Unknown index="68" dependencies="10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27"/>
      <Unknown index="69" dependencies="10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27"/>
      <Unknown index="70" dependencies="10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27"/>
      <Unknown index="71" dependencies="10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27"/>
      <Unknown index="72" dependencies="10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27"/>
      <Unknown index="73" dependencies="10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27"/>
      <Unknown index="74" dependencies="10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27"/>
      <Unknown index="75" dependencies="10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27"/>
      <Unknown index="118" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27"/>
      <Unknown index="119" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="139" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="140" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="141" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="146" dependencies=""/>
      <Unknown index="147" dependencies=""/>
      <Unknown index="148" dependencies=""/>
      <Unknown index="149" dependencies=""/>
      <Unknown index="150" dependencies=""/>
      <Unknown index="151" dependencies=""/>
      <Unknown index="183" dependencies=""/>
      <Unknown index="184" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
      <Unknown index="52"/>
      <Unknown index="53"/>
      <Unknown index="54"/>
      <Unknown index="55"/>
      <Unknown index="56"/>
      <Unknown index="57"/>
      <Unknown index="58"/>
      <Unknown index="59"/>
      <Unknown index="60"/>
      <Unknown index="61"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
      <Unknown index="64"/>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="118"/>
      <Unknown index="119"/>
      <Unknown index="139"/>
      <Unknown index="140"/>
      <Unknown index="141"/>
      <Unknown index="146"/>
      <Unknown index="147"/>
      <Unknown index="148"/>
      <Unknown index="149"/>
      <Unknown index="150"/>
      <Unknown index="151"/>
      <Unknown index="183"/>
      <Unknown index="184"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
