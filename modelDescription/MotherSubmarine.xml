<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="MotherSubmarine" guid="{aec7439b-4604-b324-6533-6339a3ea67bb}" description="The manoeuvring mother submarine of Xu, Wang, Zhang (2015), eq. (41) or a seeded segment manoeuvre: position and heading of the target, and its acoustic fixes" version="1.0.0" generationTool="uuv-fmi 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="MotherSubmarine" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Messages that come with status fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages that come with status fmi2Discard (a step the model could not complete)"/>
    <Category name="logStatusError" description="Messages that come with status fmi2Error (refused calls and arguments, model failures)"/>
    <Category name="logStatusFatal" description="Messages that come with status fmi2Fatal (a caught internal panic)"/>
    <Category name="logCalls" description="Debug: every FMI function call (only when named in SetDebugLogging)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="300.0" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="A_x" valueReference="0" description="Amplitude of the x motion, eq. (41)" causality="parameter" variability="tunable" initial="exact">
      <Real start="100.0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="w_x" valueReference="1" description="Angular frequency of the x motion, eq. (41)" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.02" unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="phi_x" valueReference="2" description="Phase of the x motion (0 in the paper)" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="x_0" valueReference="3" description="Offset of the x motion (0 in the paper)" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="A_y" valueReference="4" description="Amplitude of the y motion, eq. (41)" causality="parameter" variability="tunable" initial="exact">
      <Real start="50.0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="w_y" valueReference="5" description="Angular frequency of the y motion, eq. (41)" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.04" unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="phi_y" valueReference="6" description="Phase of the y motion (0 in the paper)" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="y_0" valueReference="7" description="Offset of the y motion (0 in the paper)" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="h_max" valueReference="8" description="Spacing of the grid t_0 + k h_max on which the heading is unwrapped, whatever the communication steps (the heading may turn less than pi per spacing)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1" unit="s" min="1e-6"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="9" description="Position x_r = x_0 + A_x sin(w_x t + phi_x), eq. (41) (manoeuvre = 1: the segment path)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="10" description="Position y_r = y_0 + A_y sin(w_y t + phi_y), eq. (41) (manoeuvre = 1: the segment path)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="psi" valueReference="11" description="Heading psi_r: the course angle atan2(y_r', x_r'), continuous (no jump at +-pi)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="U" valueReference="12" description="Diagnostic only, not for the controller: true speed sqrt(x_r'^2 + y_r'^2)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="r" valueReference="13" description="Diagnostic only, not for the controller: true yaw rate psi_r'" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="fix_period" valueReference="14" description="Acoustic fixes: time between two measurements; fix k is measured at t_k = k fix_period" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0" unit="s" min="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="fix_sigma" valueReference="15" description="Acoustic fixes: standard deviation of the Gaussian position noise, on each of x and y" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5" unit="m" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="fix_latency" valueReference="16" description="Acoustic fixes: delay from measurement to delivery; fix k arrives at t_k + fix_latency" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5" unit="s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="fix_dropout" valueReference="17" description="Acoustic fixes: probability that a fix is lost" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0" unit="1" min="0.0" max="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="fix_seed" valueReference="18" description="Acoustic fixes: seed; the noise and dropout of fix k are a pure function of (fix_seed, k)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <ScalarVariable name="x_fix" valueReference="19" description="Newest delivered acoustic fix of x: x_r(t_fix) + noise (0 before the first fix)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y_fix" valueReference="20" description="Newest delivered acoustic fix of y: y_r(t_fix) + noise (0 before the first fix)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="t_fix" valueReference="21" description="Time at which the newest delivered fix was measured (its age is time - t_fix; -1 before the first fix)" causality="output" variability="continuous" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="n_fix" valueReference="22" description="Number of acoustic fixes delivered so far (0 before the first): a new value means a new fix" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="manoeuvre" valueReference="23" description="Which path: 0 eq. (41) (the paper's); 1 seeded segments of 15-45 s whose speed and turn rate ramp over 8 s to new values within eq. (41)'s envelope (1.32-2.83 m/s, |r| &lt;= 0.0634 rad/s), starting in eq. (41)'s initial state" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="manoeuvre_seed" valueReference="24" description="Seed of the segment manoeuvre (manoeuvre = 1): its segments are a pure function of (manoeuvre_seed, segment index)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="10" dependencies="1 2 3 4 5 6 7 8 24 25"/>
      <Unknown index="11" dependencies="1 2 3 4 5 6 7 8 24 25"/>
      <Unknown index="12" dependencies="1 2 3 5 6 7 24 25"/>
      <Unknown index="13" dependencies="1 2 3 5 6 7 24 25"/>
      <Unknown index="14" dependencies="1 2 3 5 6 7 24 25"/>
      <Unknown index="20" dependencies="1 2 3 4 5 6 7 8 15 16 17 18 19 24 25"/>
      <Unknown index="21" dependencies="1 2 3 4 5 6 7 8 15 16 17 18 19 24 25"/>
      <Unknown index="22" dependencies="15 17 18 19"/>
      <Unknown index="23" dependencies="15 17 18 19"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
