<?xml version="1.0" encoding="UTF-8"?>
<!-- lag3.c: outputs x and y = x + d u, with no dependencies declared (as many exporters) -->
<fmiModelDescription fmiVersion="3.0" modelName="lag3" instantiationToken="{1a900000-0000-4000-8000-0000001a9003}"
  generationTool="teleop-cosim tests" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="lag3" canGetAndSetFMUState="false"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="1" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="der(x)" valueReference="2" causality="local" variability="continuous" derivative="1"/>
    <Float64 name="u" valueReference="3" causality="input" variability="continuous" start="0"/>
    <Float64 name="x_start" valueReference="4" causality="parameter" variability="fixed" start="0"/>
    <Float64 name="y" valueReference="5" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="d" valueReference="6" causality="parameter" variability="fixed" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1"/>
    <Output valueReference="5"/>
    <ContinuousStateDerivative valueReference="2" dependencies="3"/>
    <InitialUnknown valueReference="1" dependencies="4"/>
    <InitialUnknown valueReference="2" dependencies="3"/>
    <InitialUnknown valueReference="5" dependencies="3 4 6"/>
  </ModelStructure>
</fmiModelDescription>
