<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI 3 test FMU that asks to terminate at t_stop and can warn on every step (stop3.c);
     see tests/cosim/test_compiled_fmu.py -->
<fmiModelDescription fmiVersion="3.0" modelName="Stop3" instantiationToken="{9b3c1d0e-2f4a-4b6c-8d7e-5a0000000003}"
  generationTool="hand-written test FMU">
  <CoSimulation modelIdentifier="stop3" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="1" causality="input" start="0"/>
    <Float64 name="x" valueReference="2" causality="output"/>
    <Float64 name="t_stop" valueReference="3" causality="parameter" variability="fixed" start="0.3"/>
    <Float64 name="warn" valueReference="4" causality="parameter" variability="fixed" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
