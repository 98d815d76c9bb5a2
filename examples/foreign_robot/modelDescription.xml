<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Robots.TwoLinkArm"
  guid="{3f1b7c52-9a4e-4d0b-8e61-5b2c7a90d4e1}"
  description="2-DOF planar arm, two revolute joints: M(phi) dw/dt + C(phi, w) w + D w = tau"
  generationTool="hand-written (examples/foreign_robot), standing for another tool's export"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="TwoLinkArm"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="1"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="1.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="joint1.tau" valueReference="0" causality="input" variability="continuous" description="torque driving joint 1"><Real unit="N.m" start="0.0"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="joint2.tau" valueReference="1" causality="input" variability="continuous" description="torque driving joint 2"><Real unit="N.m" start="0.0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="joint1.phi" valueReference="2" causality="output" variability="continuous" initial="exact" description="angle of joint 1"><Real unit="rad" start="0.0"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="joint2.phi" valueReference="3" causality="output" variability="continuous" initial="exact" description="angle of joint 2"><Real unit="rad" start="0.0"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="joint1.w" valueReference="4" causality="output" variability="continuous" initial="exact" description="angular rate of joint 1"><Real unit="rad/s" start="0.0"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="joint2.w" valueReference="5" causality="output" variability="continuous" initial="exact" description="angular rate of joint 2"><Real unit="rad/s" start="0.0"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="arm.J1" valueReference="6" causality="parameter" variability="fixed" description="inertia M[1,1] (robot2dof's alpha1)"><Real unit="kg.m2" start="0.06256"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="arm.J12" valueReference="7" causality="parameter" variability="fixed" description="coupling inertia: M[1,2] = -J12/2 sin(phi1 - phi2) (robot2dof's alpha2)"><Real unit="kg.m2" start="0.00289"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="arm.J2" valueReference="8" causality="parameter" variability="fixed" description="inertia M[2,2] (robot2dof's alpha3)"><Real unit="kg.m2" start="0.04194"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="joint1.d" valueReference="9" causality="parameter" variability="fixed" description="viscous damping of joint 1"><Real unit="N.m.s/rad" start="0.0"/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="joint2.d" valueReference="10" causality="parameter" variability="fixed" description="viscous damping of joint 2"><Real unit="N.m.s/rad" start="0.0"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="nSubSteps" valueReference="0" causality="parameter" variability="fixed" description="fixed RK4 steps per communication step"><Integer start="1" min="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
