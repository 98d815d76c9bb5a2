<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="integ2" guid="{1e700000-0000-4000-8000-00000001e702}"
  generationTool="teleop-cosim tests" numberOfEventIndicators="0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="integ2" canGetAndSetFMUstate="false"/>
  <ModelExchange modelIdentifier="integ2" canGetAndSetFMUstate="false"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="x_start" valueReference="3" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="3"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="1" dependencies="4"/>
      <Unknown index="2" dependencies="3"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
