<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="integ3" instantiationToken="{1e700000-0000-4000-8000-00000001e703}"
  generationTool="teleop-cosim tests" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="integ3" canGetAndSetFMUState="false"/>
  <CoSimulation modelIdentifier="integ3" canGetAndSetFMUState="false"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="1" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="der(x)" valueReference="2" causality="local" variability="continuous" derivative="1"/>
    <Float64 name="u" valueReference="3" causality="input" variability="continuous" start="0"/>
    <Float64 name="x_start" valueReference="4" causality="parameter" variability="fixed" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <ContinuousStateDerivative valueReference="2" dependencies="3"/>
    <InitialUnknown valueReference="1" dependencies="4"/>
    <InitialUnknown valueReference="2" dependencies="3"/>
  </ModelStructure>
</fmiModelDescription>
