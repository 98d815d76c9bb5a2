<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="ball3" instantiationToken="{b0a11000-0000-4000-8000-0000000ba113}"
  generationTool="teleop-cosim tests" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="ball3" canGetAndSetFMUState="false"/>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="h" valueReference="1" causality="output" variability="continuous" initial="exact" start="1"/>
    <Float64 name="der(h)" valueReference="2" causality="local" variability="continuous" derivative="1"/>
    <Float64 name="v" valueReference="3" causality="output" variability="continuous" initial="exact" start="0"/>
    <Float64 name="der(v)" valueReference="4" causality="local" variability="continuous" derivative="3"/>
    <Float64 name="g1" valueReference="5" causality="parameter" variability="fixed" start="9.81"/>
    <Float64 name="g2" valueReference="6" causality="parameter" variability="fixed" start="6"/>
    <Float64 name="t_switch" valueReference="7" causality="parameter" variability="fixed" start="0.55"/>
    <Float64 name="e" valueReference="8" causality="parameter" variability="fixed" start="0.8"/>
    <Float64 name="f" valueReference="9" causality="input" variability="continuous" start="0"/>
    <Float64 name="g_now" valueReference="10" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="bounces" valueReference="11" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="step_event_at" valueReference="12" causality="parameter" variability="fixed" start="-1"/>
    <Float64 name="step_events" valueReference="13" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="floor" valueReference="14" causality="structuralParameter" variability="fixed" start="0"/>
    <Float64 name="z" valueReference="15" causality="local" variability="continuous" initial="calculated"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="13" dependencies=""/>
    <ContinuousStateDerivative valueReference="2" dependencies="3"/>
    <ContinuousStateDerivative valueReference="4" dependencies="9"/>
    <InitialUnknown valueReference="2" dependencies="3"/>
    <InitialUnknown valueReference="4" dependencies="9"/>
    <InitialUnknown valueReference="10" dependencies=""/>
    <InitialUnknown valueReference="11" dependencies=""/>
    <InitialUnknown valueReference="13" dependencies=""/>
    <EventIndicator valueReference="15" dependencies="1"/>
  </ModelStructure>
</fmiModelDescription>
