<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI 2 test FMU with output derivatives (derivs2.c); see tests/cosim/test_fmi_derivatives.py -->
<fmiModelDescription fmiVersion="2.0" modelName="Derivs2" guid="{5e1f0a52-7c1b-4d0e-9d6a-2f00000000d2}"
  generationTool="hand-written test FMU" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="derivs2" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="2"/>
  <ModelVariables>
    <ScalarVariable name="tau" valueReference="0" causality="input" variability="continuous"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="2" causality="output" variability="continuous"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="b" valueReference="3" causality="parameter" variability="fixed"><Real start="2"/></ScalarVariable>
    <ScalarVariable name="steps" valueReference="4" causality="output" variability="discrete"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="5" dependencies=""/>
    </Outputs>
    <InitialUnknowns/>
  </ModelStructure>
</fmiModelDescription>
