<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI 2 test FMU that asks to stop at t_stop (fmi2Discard, fmi2Terminated) and can output
     NaN from t_nan on (stop2.c); see tests/cosim/test_fmu_terminate.py -->
<fmiModelDescription fmiVersion="2.0" modelName="Stop2" guid="{6c1f3a2e-9d4b-4e8a-b0c7-5a0000000002}"
  generationTool="hand-written test FMU" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="stop2" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="g" valueReference="3" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="t_stop" valueReference="4" causality="parameter" variability="fixed" initial="exact"><Real start="0.3"/></ScalarVariable>
    <ScalarVariable name="refuse" valueReference="5" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="t_nan" valueReference="6" causality="parameter" variability="fixed" initial="exact"><Real start="1e300"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies="1"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="1"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
