<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="delayed_blade"
  instantiationToken="{8c4e0b1a-5d2f-4d7e-9a61-delayedblade3}"
  description="Delayed-inflow flap blade (rotortrim issue 12 case c), FMI 3.0: fixed-step RK4 with its own history buffer; time is the azimuth psi, rad"
  generationTool="hand-written (rotortrim tests/fmu)"
  variableNamingConvention="flat">
  <CoSimulation
    modelIdentifier="delayed_blade"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"/>
  <UnitDefinitions>
    <Unit name="rad"/>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="6.283185307179586"/>
  <ModelVariables>
    <Float64 name="time" valueReference="999" causality="independent" variability="continuous" description="azimuth psi, rad"/>
    <Float64 name="gamma" valueReference="0" causality="parameter" variability="fixed" start="5" description="Lock number"/>
    <Float64 name="P" valueReference="1" causality="parameter" variability="fixed" start="1.1025" description="flap frequency squared, per rev^2"/>
    <Float64 name="mu" valueReference="2" causality="parameter" variability="fixed" start="0.3" description="advance ratio"/>
    <Float64 name="lam0" valueReference="3" causality="parameter" variability="fixed" start="0.03" description="mean inflow ratio"/>
    <Float64 name="k_lambda" valueReference="4" causality="parameter" variability="fixed" start="0.5" description="inflow feedback gain on beta(psi - tau)"/>
    <Float64 name="tau" valueReference="5" causality="parameter" variability="fixed" start="1.5707963267948966" unit="rad" description="inflow delay"/>
    <Int32 name="steps_per_period" valueReference="100" causality="parameter" variability="fixed" start="256" description="RK4 steps per revolution N (tau*N/(2 pi) whole)"/>
    <Float64 name="theta0" valueReference="10" causality="input" start="0" unit="rad" description="collective pitch"/>
    <Float64 name="theta_s" valueReference="11" causality="input" start="0" unit="rad" description="sine cyclic pitch"/>
    <Float64 name="theta_c" valueReference="12" causality="input" start="0" unit="rad" description="cosine cyclic pitch"/>
    <Float64 name="beta" valueReference="20" causality="output" unit="rad" description="flap angle"/>
    <Float64 name="beta_dot" valueReference="21" causality="output" description="d beta / d psi"/>
    <Float64 name="int_beta" valueReference="22" causality="output" description="running integral of beta d psi from 0"/>
    <Float64 name="int_2beta_cos" valueReference="23" causality="output" description="running integral of 2 beta cos psi d psi from 0"/>
    <Float64 name="int_2beta_sin" valueReference="24" causality="output" description="running integral of 2 beta sin psi d psi from 0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="20"/>
    <Output valueReference="21"/>
    <Output valueReference="22"/>
    <Output valueReference="23"/>
    <Output valueReference="24"/>
    <InitialUnknown valueReference="20"/>
    <InitialUnknown valueReference="21"/>
    <InitialUnknown valueReference="22"/>
    <InitialUnknown valueReference="23"/>
    <InitialUnknown valueReference="24"/>
  </ModelStructure>
</fmiModelDescription>
