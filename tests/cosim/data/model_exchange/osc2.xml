<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="osc2" guid="{05c20000-0000-4000-8000-0000000005c2}"
  generationTool="teleop-cosim tests" numberOfEventIndicators="0" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="osc2" canGetAndSetFMUstate="false"/>
  <ModelVariables>
    <ScalarVariable name="q[1]" valueReference="0" causality="output" variability="continuous" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="1" causality="output" variability="continuous" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="p_1" valueReference="2" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="p_2" valueReference="3" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="s" valueReference="4" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(q[1])" valueReference="5" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="der(q[2])" valueReference="6" causality="local" variability="continuous"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="der(p_1)" valueReference="7" causality="local" variability="continuous"><Real derivative="3"/></ScalarVariable>
    <ScalarVariable name="der(p_2)" valueReference="8" causality="local" variability="continuous"><Real derivative="4"/></ScalarVariable>
    <ScalarVariable name="der(s)" valueReference="9" causality="output" variability="continuous"><Real derivative="5"/></ScalarVariable>
    <ScalarVariable name="w[1]" valueReference="10" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="w[2]" valueReference="11" causality="parameter" variability="fixed" initial="exact"><Real start="2"/></ScalarVariable>
    <ScalarVariable name="u[1]" valueReference="12" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="u[2]" valueReference="13" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="10" dependencies="1"/>
    </Outputs>
    <Derivatives>
      <Unknown index="6" dependencies="3"/>
      <Unknown index="7" dependencies="4"/>
      <Unknown index="8" dependencies="1 13"/>
      <Unknown index="9" dependencies="2 14"/>
      <Unknown index="10" dependencies="1"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="6" dependencies="3"/>
      <Unknown index="7" dependencies="4"/>
      <Unknown index="8" dependencies="1 13"/>
      <Unknown index="9" dependencies="2 14"/>
      <Unknown index="10" dependencies="1"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
