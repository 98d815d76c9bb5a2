<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="robertson" guid="{70be0000-0000-4000-8000-000000070be2}"
  generationTool="teleop-cosim tests" numberOfEventIndicators="1" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="robertson2" canGetAndSetFMUstate="false"/>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="y1" valueReference="1" causality="output" variability="continuous" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="y2" valueReference="2" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y3" valueReference="3" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(y1)" valueReference="4" causality="local" variability="continuous"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="der(y2)" valueReference="5" causality="local" variability="continuous"><Real derivative="3"/></ScalarVariable>
    <ScalarVariable name="der(y3)" valueReference="6" causality="local" variability="continuous"><Real derivative="4"/></ScalarVariable>
    <ScalarVariable name="k1" valueReference="7" causality="parameter" variability="fixed" initial="exact"><Real start="0.04"/></ScalarVariable>
    <ScalarVariable name="k2" valueReference="8" causality="parameter" variability="fixed" initial="exact"><Real start="3e7"/></ScalarVariable>
    <ScalarVariable name="k3" valueReference="9" causality="parameter" variability="fixed" initial="exact"><Real start="1e4"/></ScalarVariable>
    <ScalarVariable name="y1_mark" valueReference="11" causality="parameter" variability="fixed" initial="exact"><Real start="0.9"/></ScalarVariable>
    <ScalarVariable name="marks" valueReference="12" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="12" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="5" dependencies="2 3 4"/>
      <Unknown index="6" dependencies="2 3 4"/>
      <Unknown index="7" dependencies="3"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="5"/><Unknown index="6"/><Unknown index="7"/><Unknown index="12"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
