<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="OtherRobot" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}"
  generationTool="hand-written test FMU" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="other_robot" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="torque1" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="torque2" valueReference="1" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ext1" valueReference="2" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ext2" valueReference="3" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="pos1" valueReference="4" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="pos2" valueReference="5" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="vel1" valueReference="6" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="vel2" valueReference="7" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="acc1" valueReference="8" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="acc2" valueReference="9" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="inertia_a1" valueReference="10" causality="parameter" variability="fixed"><Real start="0.06256"/></ScalarVariable>
    <ScalarVariable name="inertia_a2" valueReference="11" causality="parameter" variability="fixed"><Real start="0.00289"/></ScalarVariable>
    <ScalarVariable name="inertia_a3" valueReference="12" causality="parameter" variability="fixed"><Real start="0.04194"/></ScalarVariable>
    <ScalarVariable name="ext_gain" valueReference="13" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies="1 2 3 4"/>
      <Unknown index="10" dependencies="1 2 3 4"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="9"/>
      <Unknown index="10"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
