<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="ball" guid="{b0a11000-0000-4000-8000-00000000ba11}"
  generationTool="teleop-cosim tests" numberOfEventIndicators="1" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="ball" canGetAndSetFMUstate="false"/>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="h" valueReference="0" causality="output" variability="continuous" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="1" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="2" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="3" causality="local" variability="continuous"><Real derivative="3"/></ScalarVariable>
    <ScalarVariable name="g1" valueReference="4" causality="parameter" variability="fixed" initial="exact"><Real start="9.81"/></ScalarVariable>
    <ScalarVariable name="g2" valueReference="5" causality="parameter" variability="fixed" initial="exact"><Real start="6"/></ScalarVariable>
    <ScalarVariable name="t_switch" valueReference="6" causality="parameter" variability="fixed" initial="exact"><Real start="0.55"/></ScalarVariable>
    <ScalarVariable name="e" valueReference="7" causality="parameter" variability="fixed" initial="exact"><Real start="0.8"/></ScalarVariable>
    <ScalarVariable name="f" valueReference="8" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="g_now" valueReference="9" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="bounces" valueReference="10" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="step_event_at" valueReference="11" causality="parameter" variability="fixed" initial="exact"><Real start="-1"/></ScalarVariable>
    <ScalarVariable name="step_events" valueReference="12" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="13" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="4" dependencies="9"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="4" dependencies="9"/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="13" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
