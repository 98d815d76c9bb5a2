<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI 3 test FMU with array outputs and their derivatives (derivs3.c); see
     tests/cosim/test_fmi_derivatives.py -->
<fmiModelDescription fmiVersion="3.0" modelName="Derivs3" instantiationToken="{5e1f0a52-7c1b-4d0e-9d6a-2f00000000d3}"
  generationTool="hand-written test FMU">
  <CoSimulation modelIdentifier="derivs3" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="tau" valueReference="1" causality="input" start="0 0"><Dimension start="2"/></Float64>
    <Float64 name="x" valueReference="2" causality="output"><Dimension start="2"/></Float64>
    <Float64 name="v" valueReference="3" causality="output"><Dimension start="2"/></Float64>
    <Float64 name="b" valueReference="4" causality="parameter" variability="fixed" start="2 0.5"><Dimension start="2"/></Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
