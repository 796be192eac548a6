<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Helicopter2DOF" instantiationToken="{9b835e54-6a95-b6db-fb6c-c302a614f933}" description="Quanser Aero 2-DOF helicopter: nonlinear pitch/yaw dynamics, eqs. (1)-(7)" version="0.1.0" generationTool="fmu-core 0.1.0" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="Helicopter2DOF" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" needsCompletedIntegratorStep="false" providesEvaluateDiscreteStates="false"/>
  <CoSimulation modelIdentifier="Helicopter2DOF" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="true" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
      <DisplayUnit name="deg/s2" factor="57.29577951308232"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="V/s">
      <BaseUnit kg="1" m="2" s="-4" A="-1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N.m/V">
      <BaseUnit s="1" A="1"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="1/s2">
      <BaseUnit s="-2"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Initialization, termination, reset and other changes of the instance's state"/>
    <Category name="logStatusWarning" description="Messages with status fmi3Warning"/>
    <Category name="logStatusDiscard" description="Messages with status fmi3Discard: a step that could not be completed"/>
    <Category name="logStatusError" description="Messages with status fmi3Error: illegal calls, bad arguments, invalid parameters"/>
    <Category name="logStatusFatal" description="Messages with status fmi3Fatal"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="50.0" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="1001" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="u1" valueReference="0" description="Voltage applied to the main (pitch) motor, q(u1)" causality="input" variability="continuous" unit="V" start="0.0"/>
    <Float64 name="u2" valueReference="1" description="Voltage applied to the tail (yaw) motor, q(u2)" causality="input" variability="continuous" unit="V" start="0.0"/>
    <Float64 name="pitch" valueReference="2" description="Pitch angle x1 = ϑ (eq. 1); start value is ϑ(0)" causality="output" variability="continuous" initial="exact" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="yaw" valueReference="3" description="Yaw angle x2 = ψ (eq. 1); start value is ψ(0)" causality="output" variability="continuous" initial="exact" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="pitch_rate" valueReference="4" description="Pitch rate x3 (eq. 1); start value is x3(0)" causality="output" variability="continuous" initial="exact" unit="rad/s" start="0.0"/>
    <Float64 name="yaw_rate" valueReference="5" description="Yaw rate x4 (eq. 1); start value is x4(0)" causality="output" variability="continuous" initial="exact" unit="rad/s" start="0.0"/>
    <Float64 name="m" valueReference="6" description="Total mass of the Aero body" causality="parameter" variability="fixed" initial="exact" unit="kg" min="0.0" start="1.07"/>
    <Float64 name="g" valueReference="7" description="Gravitational acceleration" causality="parameter" variability="fixed" initial="exact" unit="m/s2" min="0.0" start="9.81"/>
    <Float64 name="l_cm" valueReference="8" description="Distance from the pivot to the centre of mass" causality="parameter" variability="fixed" initial="exact" unit="m" min="0.0" start="0.0037247776090258197"/>
    <Float64 name="I_p" valueReference="9" description="Pitch moment of inertia about the centre of mass" causality="parameter" variability="fixed" initial="exact" unit="kg.m2" min="0.0" start="0.02119250630151403"/>
    <Float64 name="I_y" valueReference="10" description="Yaw moment of inertia" causality="parameter" variability="fixed" initial="exact" unit="kg.m2" min="0.0" start="0.0212073514475273"/>
    <Float64 name="D_Vp" valueReference="11" description="Viscous damping of pitch (the true plant's viscous friction; the controller's estimate of it may differ)" causality="parameter" variability="fixed" initial="exact" unit="N.m.s/rad" min="0.0" start="0.006828767166103791"/>
    <Float64 name="D_Vy" valueReference="12" description="Viscous damping of yaw (the true plant's viscous friction; the controller's estimate of it may differ)" causality="parameter" variability="fixed" initial="exact" unit="N.m.s/rad" min="0.0" start="0.009276095523148441"/>
    <Float64 name="K_pp" valueReference="13" description="Thrust torque gain, main motor on pitch" causality="parameter" variability="fixed" initial="exact" unit="N.m/V" start="0.0010730919832448813"/>
    <Float64 name="K_py" valueReference="14" description="Cross thrust torque gain, tail motor on pitch" causality="parameter" variability="fixed" initial="exact" unit="N.m/V" start="0.0010730919832448813"/>
    <Float64 name="K_yp" valueReference="15" description="Cross thrust torque gain, main motor on yaw" causality="parameter" variability="fixed" initial="exact" unit="N.m/V" start="0.0013678741683655108"/>
    <Float64 name="K_yy" valueReference="16" description="Thrust torque gain, tail motor on yaw" causality="parameter" variability="fixed" initial="exact" unit="N.m/V" start="0.0017177954672497112"/>
    <Boolean name="phi2_printed" valueReference="17" description="false: Coriolis term x3*x4 of the Euler-Lagrange derivation in phi2 (eq. 4); true: the paper's printed x2*x4" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Float64 name="solver_tolerance" valueReference="18" description="Bound on the estimated local error of each internal RK4 substep, relative to max(1, |x|); sets how many equal substeps a doStep takes (one at 1-5 ms by default)" causality="parameter" variability="fixed" initial="exact" min="1e-14" max="0.001" start="1e-10"/>
    <Float64 name="theta1_1" valueReference="19" description="θ1,1 = D_Vp/(I_p + m l_cm²), eq. (5)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1/s"/>
    <Float64 name="theta1_2" valueReference="20" description="θ1,2 = m g l_cm/(I_p + m l_cm²), eq. (5)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1/s2"/>
    <Float64 name="theta1_3" valueReference="21" description="θ1,3 = m l_cm²/(I_p + m l_cm²), eq. (5)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="theta2_1" valueReference="22" description="θ2,1 = D_Vy/I_y, eq. (5)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1/s"/>
    <Float64 name="theta2_2" valueReference="23" description="θ2,2 = 2 m l_cm²/I_y, eq. (5)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="beta11" valueReference="24" description="β1,1 = K_pp/(I_p + m l_cm²), eq. (6)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="beta12" valueReference="25" description="β1,2 = K_py/(I_p + m l_cm²), eq. (6)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="beta21" valueReference="26" description="β2,1 = K_yp/I_y, eq. (7)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="beta22" valueReference="27" description="β2,2 = K_yy/I_y, eq. (7)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="der(pitch)" valueReference="28" description="dx1/dt = x3, eq. (3)" causality="local" variability="continuous" unit="rad/s" derivative="2"/>
    <Float64 name="der(yaw)" valueReference="29" description="dx2/dt = x4, eq. (3)" causality="local" variability="continuous" unit="rad/s" derivative="3"/>
    <Float64 name="der(pitch_rate)" valueReference="30" description="dx3/dt = phi1' theta1 + beta11 u1 + beta12 u2, eq. (3)" causality="local" variability="continuous" unit="rad/s2" derivative="4"/>
    <Float64 name="der(yaw_rate)" valueReference="31" description="dx4/dt = phi2' theta2 - beta21 u1 + beta22 u2, eq. (3); depends on yaw only with phi2_printed" causality="local" variability="continuous" unit="rad/s2" derivative="5"/>
    <Float64 name="motor_voltage_1" valueReference="32" description="Thrust voltage v1 of the main motor's lag, dv1/dt = (u1 - v1)/motor_time_constant_1; start value is v1(0). Unused and constant while motor_time_constant_1 = 0 (the thrust then follows u1)" causality="output" variability="continuous" initial="exact" unit="V" start="0.0"/>
    <Float64 name="motor_voltage_2" valueReference="33" description="Thrust voltage v2 of the tail motor's lag, dv2/dt = (u2 - v2)/motor_time_constant_2; start value is v2(0). Unused and constant while motor_time_constant_2 = 0 (the thrust then follows u2)" causality="output" variability="continuous" initial="exact" unit="V" start="0.0"/>
    <Float64 name="der(motor_voltage_1)" valueReference="34" description="dv1/dt = (u1 - v1)/motor_time_constant_1, 0 while motor_time_constant_1 = 0" causality="local" variability="continuous" unit="V/s" derivative="32"/>
    <Float64 name="der(motor_voltage_2)" valueReference="35" description="dv2/dt = (u2 - v2)/motor_time_constant_2, 0 while motor_time_constant_2 = 0" causality="local" variability="continuous" unit="V/s" derivative="33"/>
    <Float64 name="motor_time_constant_1" valueReference="36" description="Time constant T1 of the first-order lag from u1 to the main motor's thrust voltage; 0 = off (thrust follows u1 at once, the paper's model). Typical: 0.02-0.1 s (Quanser Aero 2 manual, Table 2: R_m J_m/(k_t k_m) = 0.019 s for the bare rotor; the propeller's inertia, not published, lengthens it: an assumption)" causality="parameter" variability="fixed" initial="exact" unit="s" min="0.0" start="0.0"/>
    <Float64 name="motor_time_constant_2" valueReference="37" description="Time constant T2 of the first-order lag from u2 to the tail motor's thrust voltage; 0 = off. Typical values as for motor_time_constant_1" causality="parameter" variability="fixed" initial="exact" unit="s" min="0.0" start="0.0"/>
    <Float64 name="thrust_nonlinearity" valueReference="38" description="epsilon in [0, 1] of the thrust map g(v) = (1 - epsilon) v + epsilon v|v|/thrust_reference_voltage that replaces each voltage in the thrust terms of eq. (3); 0 = linear (off), 1 = thrust proportional to v|v| (propeller thrust ~ speed squared, speed ~ voltage: an assumption, no thrust curve is published)" causality="parameter" variability="fixed" initial="exact" min="0.0" max="1.0" start="0.0"/>
    <Float64 name="thrust_reference_voltage" valueReference="39" description="Voltage at which the nonlinear thrust map equals the linear one, g(+-V_ref) = +-V_ref: the K gains of eqs. (6)-(7) are read as secant gains there. Default 18 V, the motors' nominal voltage (Quanser Aero 2 manual, Table 2)" causality="parameter" variability="fixed" initial="exact" unit="V" min="0.0" start="18.0"/>
    <Float64 name="coulomb_pitch" valueReference="40" description="Coulomb friction of the pitch axis as an angular acceleration F_cp: dx3/dt gets -F_cp tanh(x3/coulomb_smoothing_velocity); 0 = off. No figure is published for the Aero: a study parameter (build/calibrate.sh fits it to the l = 0 hardware row of Table I)" causality="parameter" variability="fixed" initial="exact" unit="rad/s2" min="0.0" start="0.0"/>
    <Float64 name="coulomb_yaw" valueReference="41" description="Coulomb friction of the yaw axis as an angular acceleration F_cy: dx4/dt gets -F_cy tanh(x4/coulomb_smoothing_velocity); 0 = off" causality="parameter" variability="fixed" initial="exact" unit="rad/s2" min="0.0" start="0.0"/>
    <Float64 name="coulomb_smoothing_velocity" valueReference="42" description="omega_s of the smoothed Coulomb friction F tanh(omega/omega_s), which replaces sign(omega) so that the ODE stays smooth for the solvers (slope F/omega_s at rest). Default 0.01 rad/s, an assumption" causality="parameter" variability="fixed" initial="exact" unit="rad/s" min="0.0" start="0.01"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="2"/>
    <Output valueReference="3" dependencies="3"/>
    <Output valueReference="4" dependencies="4"/>
    <Output valueReference="5" dependencies="5"/>
    <Output valueReference="32" dependencies="32"/>
    <Output valueReference="33" dependencies="33"/>
    <ContinuousStateDerivative valueReference="28" dependencies="4"/>
    <ContinuousStateDerivative valueReference="29" dependencies="5"/>
    <ContinuousStateDerivative valueReference="30" dependencies="0 1 2 4 5 32 33"/>
    <ContinuousStateDerivative valueReference="31" dependencies="0 1 2 3 4 5 32 33"/>
    <ContinuousStateDerivative valueReference="34" dependencies="0 32"/>
    <ContinuousStateDerivative valueReference="35" dependencies="1 33"/>
    <InitialUnknown valueReference="19"/>
    <InitialUnknown valueReference="20"/>
    <InitialUnknown valueReference="21"/>
    <InitialUnknown valueReference="22"/>
    <InitialUnknown valueReference="23"/>
    <InitialUnknown valueReference="24"/>
    <InitialUnknown valueReference="25"/>
    <InitialUnknown valueReference="26"/>
    <InitialUnknown valueReference="27"/>
    <InitialUnknown valueReference="28"/>
    <InitialUnknown valueReference="29"/>
    <InitialUnknown valueReference="30"/>
    <InitialUnknown valueReference="31"/>
    <InitialUnknown valueReference="34"/>
    <InitialUnknown valueReference="35"/>
  </ModelStructure>
</fmiModelDescription>
