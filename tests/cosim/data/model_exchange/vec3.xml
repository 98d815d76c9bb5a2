<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="vec3" instantiationToken="{7ec30000-0000-4000-8000-0000000007e3}"
  generationTool="teleop-cosim tests" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="vec3" canGetAndSetFMUState="false"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="2" min="1" max="4"/>
    <Float64 name="u" valueReference="2" causality="input" start="0 0"><Dimension valueReference="1"/></Float64>
    <Float64 name="y" valueReference="3" causality="output"><Dimension valueReference="1"/></Float64>
    <Float64 name="s" valueReference="4" causality="output" variability="continuous" initial="exact" start="0"/>
    <Float64 name="der(s)" valueReference="5" causality="local" variability="continuous" derivative="4"/>
    <Float64 name="k" valueReference="6" causality="parameter" variability="fixed" start="1"/>
    <Float64 name="z" valueReference="7" causality="local" variability="continuous" initial="calculated"><Dimension valueReference="1"/></Float64>
    <Float64 name="level" valueReference="8" causality="output" variability="discrete" initial="calculated"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3" dependencies="4"/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
    <ContinuousStateDerivative valueReference="5" dependencies="2"/>
    <InitialUnknown valueReference="3" dependencies="4"/>
    <InitialUnknown valueReference="5" dependencies="2"/>
    <InitialUnknown valueReference="8" dependencies=""/>
    <EventIndicator valueReference="7" dependencies="4"/>
  </ModelStructure>
</fmiModelDescription>
