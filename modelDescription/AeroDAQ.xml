<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="AeroDAQ" guid="{4f746368-cf19-27b5-a4fc-c4f053ee4d82}" description="Data acquisition of the Quanser Aero between plant and controller: encoder quantization, filtered-difference rate estimation, seeded Gaussian noise, transport delay, amplifier saturation; all off by default (outputs = inputs)" version="0.1.0" generationTool="fmu-core 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="AeroDAQ" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false" completedIntegratorStepNotNeeded="true"/>
  <CoSimulation modelIdentifier="AeroDAQ" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false"/>
  <UnitDefinitions>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="Hz">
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
    <ScalarVariable name="pitch" valueReference="0" description="True pitch angle x1 (from the plant)" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="yaw" valueReference="1" description="True yaw angle x2 (from the plant)" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_rate" valueReference="2" description="True pitch rate x3 (from the plant)" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_rate" valueReference="3" description="True yaw rate x4 (from the plant)" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="u1_cmd" valueReference="4" description="Commanded main motor voltage q(u1) (from the controller)" causality="input" variability="continuous">
      <Real unit="V" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="u2_cmd" valueReference="5" description="Commanded tail motor voltage q(u2) (from the controller)" causality="input" variability="continuous">
      <Real unit="V" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_meas" valueReference="6" description="Measured pitch: the encoder reading of pitch + noise, delayed by delay_samples" causality="output" variability="discrete" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_meas" valueReference="7" description="Measured yaw: the encoder reading of yaw + noise, delayed by delay_samples" causality="output" variability="discrete" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_rate_meas" valueReference="8" description="Measured pitch rate: the true rate (rate_filter_cutoff = 0) or its filtered-difference estimate from pitch_meas's encoder reading, + noise, delayed" causality="output" variability="discrete" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_rate_meas" valueReference="9" description="Measured yaw rate: the true rate (rate_filter_cutoff = 0) or its filtered-difference estimate from yaw_meas's encoder reading, + noise, delayed" causality="output" variability="discrete" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="u1" valueReference="10" description="Applied main motor voltage sat(u1_cmd) = clamp(u1_cmd, -voltage_limit, voltage_limit), u1_cmd itself if voltage_limit = 0; memoryless, not sampled" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="u2" valueReference="11" description="Applied tail motor voltage sat(u2_cmd), as u1" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="sample_period" valueReference="12" description="Sample period T &gt; 0 of Model Exchange (time events) and of the FMI 3.0 clock 'sample'; Co-Simulation samples at every communication point and ignores it. The rate filter divides by the time elapsed between samples" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.0" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="voltage_limit" valueReference="13" description="Amplifier saturation |u| &lt;= voltage_limit after the controller's quantizer; 0 = off. The Quanser Aero's amplifier: 24 V" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="encoder_counts" valueReference="14" description="Encoder counts per revolution N (a whole number, validated at the end of initialization); the angles read as whole counts of 2 pi/N. 0 = exact angles. Quanser Aero: 2048 for pitch (quadrature). Applies to yaw too unless yaw_encoder_counts &gt; 0" causality="parameter" variability="fixed" initial="exact">
      <Real min="0.0" max="9007199254740991.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_encoder_counts" valueReference="15" description="Counts per revolution of the yaw encoder (a whole number) if &gt; 0; 0 = encoder_counts. Quanser Aero: 4096" causality="parameter" variability="fixed" initial="exact">
      <Real min="0.0" max="9007199254740991.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="encoder_floor" valueReference="16" description="false: the reading is the nearest count, round(x N/(2 pi)) (error within +-half a count, zero mean); true: the count of the last edge passed, floor(x N/(2 pi)), as a counter zeroed at x = 0 reads (error in [0, 1) count below the angle)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="rate_filter_cutoff" valueReference="17" description="0: pass the true rates through; f_c &gt; 0: estimate each rate from the measured angle, w_k = w_{k-1} + a ((th_k - th_{k-1})/T_k - w_{k-1}), a = 1 - exp(-2 pi f_c T_k), T_k the time since the previous sample, w_0 = the true rate at the first sample" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Hz" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="noise_angle_std" valueReference="18" description="Standard deviation of the Gaussian noise added to each true angle before the encoder (so a reading stays a whole count); 0 = off" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="noise_rate_std" valueReference="19" description="Standard deviation of the Gaussian noise added to each rate (true or estimated); 0 = off" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="noise_seed" valueReference="20" description="Seed of the noise generator (a whole number in [0, 2^53 - 1]); xoshiro256** seeded by splitmix64, normals by Box-Muller, four per sample; its state is part of the FMU state" causality="parameter" variability="fixed" initial="exact">
      <Real min="0.0" max="9007199254740991.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="delay_samples" valueReference="21" description="Transport delay d of the measurement path in whole samples (a whole number in [0, 100]): the outputs at sample k are the measurement of sample k - d, and that of the first sample while k &lt; d; 0 = off" causality="parameter" variability="fixed" initial="exact">
      <Real min="0.0" max="100.0" start="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="7" dependencies="1"/>
      <Unknown index="8" dependencies="2"/>
      <Unknown index="9" dependencies="1 3"/>
      <Unknown index="10" dependencies="2 4"/>
      <Unknown index="11" dependencies="5"/>
      <Unknown index="12" dependencies="6"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
