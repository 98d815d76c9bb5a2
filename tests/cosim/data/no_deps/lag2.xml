<?xml version="1.0" encoding="UTF-8"?>
<!-- lag2.c: outputs x and y = x + d u, with no dependencies declared (as many exporters) -->
<fmiModelDescription fmiVersion="2.0" modelName="lag2" guid="{1a900000-0000-4000-8000-0000001a9002}"
  generationTool="teleop-cosim tests" numberOfEventIndicators="0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="lag2" canGetAndSetFMUstate="false"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="x_start" valueReference="3" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="4" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="d" valueReference="5" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1"/>
      <Unknown index="5"/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="3"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="1" dependencies="4"/>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="5" dependencies="3 4 6"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
