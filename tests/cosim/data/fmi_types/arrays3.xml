<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI 3 test FMU with arrays and a structural parameter (arrays3.c); see
     tests/cosim/test_fmi_arrays.py -->
<fmiModelDescription fmiVersion="3.0" modelName="Arrays3" instantiationToken="{5e1f0a52-7c1b-4d0e-9d6a-2f00000000a3}"
  generationTool="hand-written test FMU">
  <CoSimulation modelIdentifier="arrays3" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="3"/>
    <Float64 name="A" valueReference="2" causality="input" start="0 0 0 0 0 0"><Dimension start="2"/><Dimension start="3"/></Float64>
    <Float64 name="scale" valueReference="3" causality="parameter" variability="fixed" start="1 2 3 4 5 6"><Dimension start="2"/><Dimension start="3"/></Float64>
    <Float64 name="B" valueReference="4" causality="output"><Dimension start="2"/><Dimension start="3"/></Float64>
    <Int32 name="K" valueReference="5" causality="input" variability="discrete" start="0 0 0"><Dimension start="3"/></Int32>
    <Int32 name="K2" valueReference="6" causality="output" variability="discrete"><Dimension start="3"/></Int32>
    <Float32 name="F" valueReference="7" causality="input" start="0 0"><Dimension start="2"/></Float32>
    <Float32 name="G" valueReference="8" causality="output"><Dimension start="2"/></Float32>
    <Boolean name="fl" valueReference="9" causality="input" variability="discrete" start="false false"><Dimension start="2"/></Boolean>
    <Boolean name="nfl" valueReference="10" causality="output" variability="discrete"><Dimension start="2"/></Boolean>
    <Float64 name="x" valueReference="11" causality="input" start="0 0 0"><Dimension valueReference="1"/></Float64>
    <Float64 name="w" valueReference="12" causality="parameter" variability="fixed" start="1 2 3"><Dimension valueReference="1"/></Float64>
    <Float64 name="cx" valueReference="13" causality="output"><Dimension valueReference="1"/></Float64>
    <Float64 name="S" valueReference="14" causality="output"><Dimension valueReference="1"/></Float64>
    <String name="label" valueReference="15" causality="output" variability="discrete"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies="2"/>
    <Output valueReference="6" dependencies="5"/>
    <Output valueReference="8" dependencies="7"/>
    <Output valueReference="10" dependencies="9"/>
    <Output valueReference="13" dependencies="11"/>
    <Output valueReference="14" dependencies=""/>
    <Output valueReference="15" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
