<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="robertson" instantiationToken="{70be0000-0000-4000-8000-000000070be3}"
  generationTool="teleop-cosim tests" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="robertson3" canGetAndSetFMUState="false"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="y1" valueReference="1" causality="output" variability="continuous" initial="exact" start="1"/>
    <Float64 name="y2" valueReference="2" causality="output" variability="continuous" initial="exact" start="0"/>
    <Float64 name="y3" valueReference="3" causality="output" variability="continuous" initial="exact" start="0"/>
    <Float64 name="der(y1)" valueReference="4" causality="local" variability="continuous" derivative="1"/>
    <Float64 name="der(y2)" valueReference="5" causality="local" variability="continuous" derivative="2"/>
    <Float64 name="der(y3)" valueReference="6" causality="local" variability="continuous" derivative="3"/>
    <Float64 name="k1" valueReference="7" causality="parameter" variability="fixed" start="0.04"/>
    <Float64 name="k2" valueReference="8" causality="parameter" variability="fixed" start="3e7"/>
    <Float64 name="k3" valueReference="9" causality="parameter" variability="fixed" start="1e4"/>
    <Float64 name="z" valueReference="10" causality="local" variability="continuous" initial="calculated"/>
    <Float64 name="y1_mark" valueReference="11" causality="parameter" variability="fixed" start="0.9"/>
    <Float64 name="marks" valueReference="12" causality="output" variability="discrete" initial="calculated"/>
    <Boolean name="dae" valueReference="13" causality="structuralParameter" variability="fixed" start="false"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="12" dependencies=""/>
    <ContinuousStateDerivative valueReference="4" dependencies="1 2 3"/>
    <ContinuousStateDerivative valueReference="5" dependencies="1 2 3"/>
    <ContinuousStateDerivative valueReference="6" dependencies="2"/>
    <InitialUnknown valueReference="4"/><InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/><InitialUnknown valueReference="12"/>
    <EventIndicator valueReference="10" dependencies="1"/>
  </ModelStructure>
</fmiModelDescription>
