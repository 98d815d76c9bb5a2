<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="counter" instantiationToken="{c0c00000-0000-4000-8000-00000000c0c3}"
  generationTool="teleop-cosim tests" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="counter3" canGetAndSetFMUState="false" needsCompletedIntegratorStep="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="1" causality="output" variability="continuous" initial="exact" start="0"/>
    <Float64 name="der(x)" valueReference="2" causality="local" variability="continuous" derivative="1"/>
    <Float64 name="n" valueReference="3" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="period" valueReference="4" causality="parameter" variability="fixed" start="0.1"/>
    <Float64 name="stop_at" valueReference="5" causality="parameter" variability="fixed" start="0.45"/>
    <Float64 name="mode" valueReference="6" causality="parameter" variability="fixed" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
    <ContinuousStateDerivative valueReference="2" dependencies=""/>
    <InitialUnknown valueReference="2"/><InitialUnknown valueReference="3"/>
  </ModelStructure>
</fmiModelDescription>
