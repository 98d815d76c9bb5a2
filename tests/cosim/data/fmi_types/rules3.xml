<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI 3 test FMU of rules3.c: counts its input sets, a local g with initial="approx";
     see tests/cosim/test_fmu_rules.py -->
<fmiModelDescription fmiVersion="3.0" modelName="Rules3" instantiationToken="{9b3c1d0e-2f4a-4b6c-8d7e-5a0000000033}"
  generationTool="hand-written test FMU">
  <CoSimulation modelIdentifier="rules3" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="1" causality="input" start="0"/>
    <Float64 name="x" valueReference="2" causality="output"/>
    <Float64 name="t_stop" valueReference="3" causality="parameter" variability="fixed" start="1e9"/>
    <Float64 name="warn" valueReference="4" causality="parameter" variability="fixed" start="0"/>
    <Float64 name="nset" valueReference="5" causality="output"/>
    <Float64 name="y" valueReference="6" causality="output"/>
    <Float64 name="g" valueReference="7" causality="local" variability="continuous" initial="approx" start="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="6" dependencies="1"/>
  </ModelStructure>
</fmiModelDescription>
