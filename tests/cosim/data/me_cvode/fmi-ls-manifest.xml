<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI-LS-DAE 1.0.0-alpha manifest (schema fmi3LayeredStandardDaeManifest.xsd): the
     Boolean structural parameter `dae` (value reference 13) switches DAE mode on. -->
<fmiDAEManifest xmlns:fmi-ls="http://fmi-standard.org/fmi-ls-manifest"
  fmi-ls:fmi-ls-name="org.fmi-standard.fmi-ls-dae" fmi-ls:fmi-ls-version="1.0.0-alpha.1"
  fmi-ls:fmi-ls-description="Layered standard for DAE support in FMI.">
  <EnableDAEParameter valueReference="13"/>
  <AlgebraicVariables/>
  <ModelStructure/>
</fmiDAEManifest>
