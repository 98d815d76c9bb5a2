<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI 3 test FMU with every numeric type (types3.c); see tests/cosim/test_fmi_types.py -->
<fmiModelDescription fmiVersion="3.0" modelName="Types3" instantiationToken="{5e1f0a52-7c1b-4d0e-9d6a-2f0000000003}"
  generationTool="hand-written test FMU">
  <CoSimulation modelIdentifier="types3" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
    <EnumerationType name="Mode"><Item name="a" value="1"/><Item name="b" value="2"/><Item name="c" value="3"/></EnumerationType>
  </TypeDefinitions>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u_Float64" valueReference="1" causality="input" start="0"/>
    <Float32 name="u_Float32" valueReference="2" causality="input" start="0"/>
    <Int8 name="u_Int8" valueReference="3" causality="input" variability="discrete" start="0"/>
    <UInt8 name="u_UInt8" valueReference="4" causality="input" variability="discrete" start="0"/>
    <Int16 name="u_Int16" valueReference="5" causality="input" variability="discrete" start="0"/>
    <UInt16 name="u_UInt16" valueReference="6" causality="input" variability="discrete" start="0"/>
    <Int32 name="u_Int32" valueReference="7" causality="input" variability="discrete" start="0"/>
    <UInt32 name="u_UInt32" valueReference="8" causality="input" variability="discrete" start="0"/>
    <Int64 name="u_Int64" valueReference="9" causality="input" variability="discrete" start="0"/>
    <UInt64 name="u_UInt64" valueReference="10" causality="input" variability="discrete" start="0"/>
    <Boolean name="u_Boolean" valueReference="11" causality="input" variability="discrete" start="false"/>
    <Enumeration name="u_Enumeration" valueReference="12" causality="input" variability="discrete" declaredType="Mode" start="1"/>
    <Float64 name="y_Float64" valueReference="21" causality="output"/>
    <Float32 name="y_Float32" valueReference="22" causality="output"/>
    <Int8 name="y_Int8" valueReference="23" causality="output" variability="discrete"/>
    <UInt8 name="y_UInt8" valueReference="24" causality="output" variability="discrete"/>
    <Int16 name="y_Int16" valueReference="25" causality="output" variability="discrete"/>
    <UInt16 name="y_UInt16" valueReference="26" causality="output" variability="discrete"/>
    <Int32 name="y_Int32" valueReference="27" causality="output" variability="discrete"/>
    <UInt32 name="y_UInt32" valueReference="28" causality="output" variability="discrete"/>
    <Int64 name="y_Int64" valueReference="29" causality="output" variability="discrete"/>
    <UInt64 name="y_UInt64" valueReference="30" causality="output" variability="discrete"/>
    <Boolean name="y_Boolean" valueReference="31" causality="output" variability="discrete"/>
    <Enumeration name="y_Enumeration" valueReference="32" causality="output" variability="discrete" declaredType="Mode"/>
    <Float64 name="p_Float64" valueReference="41" causality="parameter" variability="fixed" start="0.5"/>
    <Float32 name="p_Float32" valueReference="42" causality="parameter" variability="fixed" start="0.5"/>
    <Int8 name="p_Int8" valueReference="43" causality="parameter" variability="fixed" start="1"/>
    <UInt8 name="p_UInt8" valueReference="44" causality="parameter" variability="fixed" start="1"/>
    <Int16 name="p_Int16" valueReference="45" causality="parameter" variability="fixed" start="1"/>
    <UInt16 name="p_UInt16" valueReference="46" causality="parameter" variability="fixed" start="1"/>
    <Int32 name="p_Int32" valueReference="47" causality="parameter" variability="fixed" start="1"/>
    <UInt32 name="p_UInt32" valueReference="48" causality="parameter" variability="fixed" start="1"/>
    <Int64 name="p_Int64" valueReference="49" causality="parameter" variability="fixed" start="1"/>
    <UInt64 name="p_UInt64" valueReference="50" causality="parameter" variability="fixed" start="1"/>
    <Boolean name="p_Boolean" valueReference="51" causality="parameter" variability="fixed" start="false"/>
    <Enumeration name="p_Enumeration" valueReference="52" causality="parameter" variability="fixed" declaredType="Mode" start="1"/>
    <String name="mode" valueReference="60" causality="parameter" variability="fixed"><Start value="add"/></String>
    <Binary name="blob" valueReference="61" causality="parameter" variability="fixed"><Start value=""/></Binary>
    <String name="label" valueReference="62" causality="output" variability="discrete"/>
    <Float64 name="arr" valueReference="63" causality="output"><Dimension start="2"/></Float64>
    <Float64 name="arr_p" valueReference="64" causality="parameter" variability="fixed" start="1 2"><Dimension start="2"/></Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="21" dependencies="1"/>
    <Output valueReference="22" dependencies="2"/>
    <Output valueReference="23" dependencies="3"/>
    <Output valueReference="24" dependencies="4"/>
    <Output valueReference="25" dependencies="5"/>
    <Output valueReference="26" dependencies="6"/>
    <Output valueReference="27" dependencies="7"/>
    <Output valueReference="28" dependencies="8"/>
    <Output valueReference="29" dependencies="9"/>
    <Output valueReference="30" dependencies="10"/>
    <Output valueReference="31" dependencies="11"/>
    <Output valueReference="32" dependencies="12"/>
    <Output valueReference="62" dependencies=""/>
    <Output valueReference="63" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
