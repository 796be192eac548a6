<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="QuantizedAdaptiveController" guid="{f63defc8-b1b9-f976-bcb4-c4917fc2d67f}" description="Adaptive backstepping controller of the 2-DOF helicopter with uniformly quantized inputs, eqs. (8)-(27)" version="0.1.0" generationTool="fmu-core 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="2">
  <ModelExchange modelIdentifier="QuantizedAdaptiveController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true" completedIntegratorStepNotNeeded="true"/>
  <CoSimulation modelIdentifier="QuantizedAdaptiveController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false"/>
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
    <Unit name="V2.s">
      <BaseUnit kg="2" m="4" s="-5" A="-2"/>
    </Unit>
    <Unit name="V2">
      <BaseUnit kg="2" m="4" s="-6" A="-2"/>
    </Unit>
    <Unit name="rad2">
      <BaseUnit rad="2"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="rad2.s">
      <BaseUnit s="1" rad="2"/>
    </Unit>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Initialization, termination, reset and other changes of the instance's state"/>
    <Category name="logStatusWarning" description="Messages with status fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages with status fmi2Discard: a step that could not be completed"/>
    <Category name="logStatusError" description="Messages with status fmi2Error: illegal calls, bad arguments, invalid parameters"/>
    <Category name="logStatusFatal" description="Messages with status fmi2Fatal"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="50.0" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="pitch" valueReference="0" description="Measured pitch angle x1" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="yaw" valueReference="1" description="Measured yaw angle x2" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_rate" valueReference="2" description="Measured pitch rate x3" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_rate" valueReference="3" description="Measured yaw rate x4" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_ref_ext" valueReference="4" description="External pitch reference x_r1 (used if external_reference)" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_ref_ext_d1" valueReference="5" description="Its first derivative" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_ref_ext_d2" valueReference="6" description="Its second derivative" causality="input" variability="continuous">
      <Real unit="rad/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_ref_ext" valueReference="7" description="External yaw reference x_r2 (used if external_reference)" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_ref_ext_d1" valueReference="8" description="Its first derivative" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_ref_ext_d2" valueReference="9" description="Its second derivative" causality="input" variability="continuous">
      <Real unit="rad/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="u1" valueReference="10" description="Quantized main motor voltage q(u1), eq. (8); directional derivatives take dq/du = 0 for l1 &gt; 0 (piecewise constant), 1 for l1 = 0" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="u2" valueReference="11" description="Quantized tail motor voltage q(u2), eq. (8); directional derivatives take dq/du = 0 for l2 &gt; 0 (piecewise constant), 1 for l2 = 0" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="u1_unquantized" valueReference="12" description="Control law u1 before quantization, eq. (19)" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="u2_unquantized" valueReference="13" description="Control law u2 before quantization, eq. (19)" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="d1" valueReference="14" description="Quantization error d1 = q(u1) - u1, eq. (39)" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="d2" valueReference="15" description="Quantization error d2 = q(u2) - u2, eq. (39)" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="z1" valueReference="16" description="Pitch tracking error z1 = x1 - x_r1, eq. (9)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="z2" valueReference="17" description="Yaw tracking error z2 = x2 - x_r2, eq. (10)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="z3" valueReference="18" description="z3 = x3 - alpha1 - dx_r1, eq. (11)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="z4" valueReference="19" description="z4 = x4 - alpha2 - dx_r2, eq. (12)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="z_norm" valueReference="20" description="Norm of the error vector ||z|| = ||(z1, z2, z3, z4)||" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="mu" valueReference="21" description="Ultimate bound mu of Theorem 2, eq. (45), with |beta_i| delta read as ||(beta_i1 delta_1, beta_i2 delta_2)|| and beta = beta_hat(0)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="theta1_hat_1" valueReference="22" description="Estimate θ̂1,1 (eqs. 24-27, projected)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="theta1_hat_2" valueReference="23" description="Estimate θ̂1,2 (eqs. 24-27, projected)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="theta1_hat_3" valueReference="24" description="Estimate θ̂1,3 (eqs. 24-27, projected)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="theta2_hat_1" valueReference="25" description="Estimate θ̂2,1 (eqs. 24-27, projected)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="theta2_hat_2" valueReference="26" description="Estimate θ̂2,2 (eqs. 24-27, projected)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="beta1_hat_1" valueReference="27" description="Estimate β̂1,1 (eqs. 24-27, projected)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="beta1_hat_2" valueReference="28" description="Estimate β̂1,2 (eqs. 24-27, projected)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="beta2_hat_1" valueReference="29" description="Estimate -β̂2,1 (first element of β̂2, eq. 23) (eqs. 24-27, projected)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="beta2_hat_2" valueReference="30" description="Estimate β̂2,2 (eqs. 24-27, projected)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="det_B_hat" valueReference="31" description="Determinant of B_hat = [beta1_hat; beta2_hat], eq. (20)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="pitch_ref" valueReference="32" description="Pitch reference x_r1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_ref_d1" valueReference="33" description="First derivative of the pitch reference" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_ref_d2" valueReference="34" description="Second derivative of the pitch reference" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_ref" valueReference="35" description="Yaw reference x_r2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_ref_d1" valueReference="36" description="First derivative of the yaw reference" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_ref_d2" valueReference="37" description="Second derivative of the yaw reference" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="z_track" valueReference="38" description="Total tracking error, integral of z1^2 + z2^2, eq. (46)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad2.s"/>
    </ScalarVariable>
    <ScalarVariable name="u_total" valueReference="39" description="Total voltage use, integral of q(u1)^2 + q(u2)^2 (applied voltages), eq. (47)" causality="output" variability="continuous" initial="calculated">
      <Real unit="V2.s"/>
    </ScalarVariable>
    <ScalarVariable name="c1" valueReference="40" description="Design gain c1 of the virtual control alpha1, eq. (13)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" min="0.0" start="6.0"/>
    </ScalarVariable>
    <ScalarVariable name="c2" valueReference="41" description="Design gain c2 of the virtual control alpha2, eq. (14)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" min="0.0" start="6.0"/>
    </ScalarVariable>
    <ScalarVariable name="c3" valueReference="42" description="Design gain c3, eq. (21)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" min="0.0" start="3.0"/>
    </ScalarVariable>
    <ScalarVariable name="c4" valueReference="43" description="Design gain c4, eq. (22)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" min="0.0" start="3.0"/>
    </ScalarVariable>
    <ScalarVariable name="gamma1_1" valueReference="44" description="Adaptation gain for θ̂1,1 (diagonal of Γ)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="gamma1_2" valueReference="45" description="Adaptation gain for θ̂1,2 (diagonal of Γ)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="gamma1_3" valueReference="46" description="Adaptation gain for θ̂1,3 (diagonal of Γ)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="gamma2_1" valueReference="47" description="Adaptation gain for θ̂2,1 (diagonal of Γ)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="gamma2_2" valueReference="48" description="Adaptation gain for θ̂2,2 (diagonal of Γ)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="gamma3_1" valueReference="49" description="Adaptation gain for β̂1,1 (diagonal of Γ)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="gamma3_2" valueReference="50" description="Adaptation gain for β̂1,2 (diagonal of Γ)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="gamma4_1" valueReference="51" description="Adaptation gain for -β̂2,1 (first element of β̂2, eq. 23) (diagonal of Γ)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="gamma4_2" valueReference="52" description="Adaptation gain for β̂2,2 (diagonal of Γ)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="l1" valueReference="53" description="Quantization interval l1 of input 1, eq. (8); 0 = no quantization" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="l2" valueReference="54" description="Quantization interval l2 of input 2, eq. (8); 0 = no quantization" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="u10" valueReference="55" description="u_{1,0} of eq. (8): q(u1) = 0 for |u1| &lt; u_{1,0} + l1/2; must exceed -l1/2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="u20" valueReference="56" description="u_{2,0} of eq. (8): q(u2) = 0 for |u2| &lt; u_{2,0} + l2/2; must exceed -l2/2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="lambda" valueReference="57" description="lambda of eq. (44)-(45), 0 &lt; lambda &lt; 1" causality="parameter" variability="fixed" initial="exact">
      <Real min="0.0" max="1.0" start="0.999"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_ref_amplitude" valueReference="58" description="Amplitude of the internal pitch reference A sin(2 pi f t) + offset" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="0.6981317007977318"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_ref_frequency" valueReference="59" description="Frequency of the internal pitch reference" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Hz" min="0.0" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_ref_offset" valueReference="60" description="Offset of the internal pitch reference" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_ref_amplitude" valueReference="61" description="Amplitude of the internal yaw reference A sin(2 pi f t) + offset" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_ref_frequency" valueReference="62" description="Frequency of the internal yaw reference" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Hz" min="0.0" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_ref_offset" valueReference="63" description="Offset of the internal yaw reference" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="external_reference" valueReference="64" description="true: take the reference and its derivatives from the *_ref_ext inputs; false: internal sine generator" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="phi2_printed" valueReference="65" description="false: Coriolis term x3*x4 in phi2 (eq. 4, Euler-Lagrange); true: the paper's printed x2*x4" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="theta1_hat0_1" valueReference="66" description="Initial estimate θ̂1,1(0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.322"/>
    </ScalarVariable>
    <ScalarVariable name="theta1_hat0_2" valueReference="67" description="Initial estimate θ̂1,2(0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.8436"/>
    </ScalarVariable>
    <ScalarVariable name="theta1_hat0_3" valueReference="68" description="Initial estimate θ̂1,3(0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0007"/>
    </ScalarVariable>
    <ScalarVariable name="theta2_hat0_1" valueReference="69" description="Initial estimate θ̂2,1(0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.4374"/>
    </ScalarVariable>
    <ScalarVariable name="theta2_hat0_2" valueReference="70" description="Initial estimate θ̂2,2(0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0014"/>
    </ScalarVariable>
    <ScalarVariable name="beta1_hat0_1" valueReference="71" description="Initial estimate β̂1,1(0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0506"/>
    </ScalarVariable>
    <ScalarVariable name="beta1_hat0_2" valueReference="72" description="Initial estimate β̂1,2(0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0506"/>
    </ScalarVariable>
    <ScalarVariable name="beta2_hat0_1" valueReference="73" description="Initial estimate -β̂2,1 (first element of β̂2, eq. 23)(0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-0.0645"/>
    </ScalarVariable>
    <ScalarVariable name="beta2_hat0_2" valueReference="74" description="Initial estimate β̂2,2(0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.081"/>
    </ScalarVariable>
    <ScalarVariable name="theta1_hat_min_1" valueReference="75" description="Lower projection bound of θ̂1,1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0322"/>
    </ScalarVariable>
    <ScalarVariable name="theta1_hat_min_2" valueReference="76" description="Lower projection bound of θ̂1,2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.18436"/>
    </ScalarVariable>
    <ScalarVariable name="theta1_hat_min_3" valueReference="77" description="Lower projection bound of θ̂1,3" causality="parameter" variability="fixed" initial="exact">
      <Real start="7.000000000000001e-5"/>
    </ScalarVariable>
    <ScalarVariable name="theta2_hat_min_1" valueReference="78" description="Lower projection bound of θ̂2,1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.04374"/>
    </ScalarVariable>
    <ScalarVariable name="theta2_hat_min_2" valueReference="79" description="Lower projection bound of θ̂2,2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.00014000000000000001"/>
    </ScalarVariable>
    <ScalarVariable name="beta1_hat_min_1" valueReference="80" description="Lower projection bound of β̂1,1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.00506"/>
    </ScalarVariable>
    <ScalarVariable name="beta1_hat_min_2" valueReference="81" description="Lower projection bound of β̂1,2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.00506"/>
    </ScalarVariable>
    <ScalarVariable name="beta2_hat_min_1" valueReference="82" description="Lower projection bound of -β̂2,1 (first element of β̂2, eq. 23)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-0.645"/>
    </ScalarVariable>
    <ScalarVariable name="beta2_hat_min_2" valueReference="83" description="Lower projection bound of β̂2,2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.008100000000000001"/>
    </ScalarVariable>
    <ScalarVariable name="theta1_hat_max_1" valueReference="84" description="Upper projection bound of θ̂1,1" causality="parameter" variability="fixed" initial="exact">
      <Real start="3.22"/>
    </ScalarVariable>
    <ScalarVariable name="theta1_hat_max_2" valueReference="85" description="Upper projection bound of θ̂1,2" causality="parameter" variability="fixed" initial="exact">
      <Real start="18.436"/>
    </ScalarVariable>
    <ScalarVariable name="theta1_hat_max_3" valueReference="86" description="Upper projection bound of θ̂1,3" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.007"/>
    </ScalarVariable>
    <ScalarVariable name="theta2_hat_max_1" valueReference="87" description="Upper projection bound of θ̂2,1" causality="parameter" variability="fixed" initial="exact">
      <Real start="4.3740000000000006"/>
    </ScalarVariable>
    <ScalarVariable name="theta2_hat_max_2" valueReference="88" description="Upper projection bound of θ̂2,2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.014"/>
    </ScalarVariable>
    <ScalarVariable name="beta1_hat_max_1" valueReference="89" description="Upper projection bound of β̂1,1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.506"/>
    </ScalarVariable>
    <ScalarVariable name="beta1_hat_max_2" valueReference="90" description="Upper projection bound of β̂1,2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.506"/>
    </ScalarVariable>
    <ScalarVariable name="beta2_hat_max_1" valueReference="91" description="Upper projection bound of -β̂2,1 (first element of β̂2, eq. 23)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-0.006450000000000001"/>
    </ScalarVariable>
    <ScalarVariable name="beta2_hat_max_2" valueReference="92" description="Upper projection bound of β̂2,2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.81"/>
    </ScalarVariable>
    <ScalarVariable name="det_B_min" valueReference="93" description="Smallest det(B_hat) accepted; a step that would go below it is discarded" causality="parameter" variability="fixed" initial="exact">
      <Real min="0.0" start="1e-9"/>
    </ScalarVariable>
    <ScalarVariable name="sample_period" valueReference="94" description="Model Exchange: &gt; 0 runs the sampled-data algorithm of Co-Simulation with time events every sample_period; 0 runs the continuous-time controller with quantizer state events. Co-Simulation samples at every communication point and ignores it" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.0" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="quantizer_hysteresis" valueReference="95" description="Model Exchange, continuous mode only (beyond the paper): q(u) changes only once u is this far past a cell boundary, which bounds the switching rate when the loop slides along a boundary" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V" min="0.0" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="max_event_rate" valueReference="96" description="Model Exchange, continuous mode: quantizer switches faster than this on average over a block of 100 switches end the simulation with a Discard status (event storm guard)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" min="0.0" start="100000.0"/>
    </ScalarVariable>
    <ScalarVariable name="der(theta1_hat_1)" valueReference="97" description="Proj{Gamma1 phi1 z3}, eq. (24)" causality="local" variability="continuous">
      <Real derivative="23"/>
    </ScalarVariable>
    <ScalarVariable name="der(theta1_hat_2)" valueReference="98" description="Proj{Gamma1 phi1 z3}, eq. (24)" causality="local" variability="continuous">
      <Real derivative="24"/>
    </ScalarVariable>
    <ScalarVariable name="der(theta1_hat_3)" valueReference="99" description="Proj{Gamma1 phi1 z3}, eq. (24)" causality="local" variability="continuous">
      <Real derivative="25"/>
    </ScalarVariable>
    <ScalarVariable name="der(theta2_hat_1)" valueReference="100" description="Proj{Gamma2 phi2 z4}, eq. (25)" causality="local" variability="continuous">
      <Real derivative="26"/>
    </ScalarVariable>
    <ScalarVariable name="der(theta2_hat_2)" valueReference="101" description="Proj{Gamma2 phi2 z4}, eq. (25)" causality="local" variability="continuous">
      <Real derivative="27"/>
    </ScalarVariable>
    <ScalarVariable name="der(beta1_hat_1)" valueReference="102" description="Proj{Gamma3 u z3}, eq. (26)" causality="local" variability="continuous">
      <Real derivative="28"/>
    </ScalarVariable>
    <ScalarVariable name="der(beta1_hat_2)" valueReference="103" description="Proj{Gamma3 u z3}, eq. (26)" causality="local" variability="continuous">
      <Real derivative="29"/>
    </ScalarVariable>
    <ScalarVariable name="der(beta2_hat_1)" valueReference="104" description="Proj{Gamma4 u z4}, eq. (27)" causality="local" variability="continuous">
      <Real derivative="30"/>
    </ScalarVariable>
    <ScalarVariable name="der(beta2_hat_2)" valueReference="105" description="Proj{Gamma4 u z4}, eq. (27)" causality="local" variability="continuous">
      <Real derivative="31"/>
    </ScalarVariable>
    <ScalarVariable name="der(z_track)" valueReference="106" description="z1^2 + z2^2, eq. (46)" causality="local" variability="continuous">
      <Real derivative="39" unit="rad2"/>
    </ScalarVariable>
    <ScalarVariable name="der(u_total)" valueReference="107" description="q(u1)^2 + q(u2)^2, eq. (47)" causality="local" variability="continuous">
      <Real derivative="40" unit="V2"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="11" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="12" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="13" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="14" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="17" dependencies="1 5"/>
      <Unknown index="18" dependencies="2 8"/>
      <Unknown index="19" dependencies="1 3 5 6"/>
      <Unknown index="20" dependencies="2 4 8 9"/>
      <Unknown index="21" dependencies="1 2 3 4 5 6 8 9"/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies="23"/>
      <Unknown index="24" dependencies="24"/>
      <Unknown index="25" dependencies="25"/>
      <Unknown index="26" dependencies="26"/>
      <Unknown index="27" dependencies="27"/>
      <Unknown index="28" dependencies="28"/>
      <Unknown index="29" dependencies="29"/>
      <Unknown index="30" dependencies="30"/>
      <Unknown index="31" dependencies="31"/>
      <Unknown index="32" dependencies="28 29 30 31"/>
      <Unknown index="33" dependencies="5"/>
      <Unknown index="34" dependencies="6"/>
      <Unknown index="35" dependencies="7"/>
      <Unknown index="36" dependencies="8"/>
      <Unknown index="37" dependencies="9"/>
      <Unknown index="38" dependencies="10"/>
      <Unknown index="39" dependencies="39"/>
      <Unknown index="40" dependencies="40"/>
    </Outputs>
    <Derivatives>
      <Unknown index="98" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="99" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="100" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="101" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="102" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="103" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="104" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="105" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="106" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
      <Unknown index="107" dependencies="1 2 5 8"/>
      <Unknown index="108" dependencies="1 2 3 4 5 6 7 8 9 10 23 24 25 26 27 28 29 30 31"/>
    </Derivatives>
    <InitialUnknowns>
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
      <Unknown index="98"/>
      <Unknown index="99"/>
      <Unknown index="100"/>
      <Unknown index="101"/>
      <Unknown index="102"/>
      <Unknown index="103"/>
      <Unknown index="104"/>
      <Unknown index="105"/>
      <Unknown index="106"/>
      <Unknown index="107"/>
      <Unknown index="108"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
