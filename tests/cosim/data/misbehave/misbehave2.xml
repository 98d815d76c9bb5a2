<?xml version="1.0" encoding="UTF-8"?>
<!-- a misbehaving FMI 2 test FMU (misbehave2.c); see tests/cosim/test_fmu_isolation.py -->
<fmiModelDescription fmiVersion="2.0" modelName="Misbehave2" guid="{9d3c5e10-1b1a-4f55-8a0e-2f00000000a2}"
  generationTool="hand-written test FMU" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="misbehave2" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="crash_at" valueReference="2" causality="parameter" variability="fixed"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="hang_at" valueReference="3" causality="parameter" variability="fixed"><Real start="1e300"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
    </Outputs>
    <InitialUnknowns/>
  </ModelStructure>
</fmiModelDescription>
