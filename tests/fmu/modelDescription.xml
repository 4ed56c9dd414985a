<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="delayed_blade"
  guid="{8c4e0b1a-5d2f-4d7e-9a61-delayedblade2}"
  description="Delayed-inflow flap blade (rotortrim issue 12 case c): fixed-step RK4 with its own history buffer; time is the azimuth psi, rad"
  generationTool="hand-written (rotortrim tests/fmu)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="delayed_blade"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="rad"/>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="6.283185307179586"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="gamma" valueReference="0" causality="parameter" variability="fixed" description="Lock number"><Real start="5"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="P" valueReference="1" causality="parameter" variability="fixed" description="flap frequency squared, per rev^2"><Real start="1.1025"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="mu" valueReference="2" causality="parameter" variability="fixed" description="advance ratio"><Real start="0.3"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="lam0" valueReference="3" causality="parameter" variability="fixed" description="mean inflow ratio"><Real start="0.03"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="k_lambda" valueReference="4" causality="parameter" variability="fixed" description="inflow feedback gain on beta(psi - tau)"><Real start="0.5"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="tau" valueReference="5" causality="parameter" variability="fixed" description="inflow delay, rad of psi"><Real start="1.5707963267948966" unit="rad"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="steps_per_period" valueReference="100" causality="parameter" variability="fixed" description="RK4 steps per revolution N (tau*N/(2 pi) whole)"><Integer start="256"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="theta0" valueReference="10" causality="input" variability="continuous" description="collective pitch, rad"><Real start="0" unit="rad"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="theta_s" valueReference="11" causality="input" variability="continuous" description="sine cyclic pitch, rad"><Real start="0" unit="rad"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="theta_c" valueReference="12" causality="input" variability="continuous" description="cosine cyclic pitch, rad"><Real start="0" unit="rad"/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="beta" valueReference="20" causality="output" variability="continuous" initial="calculated" description="flap angle, rad"><Real unit="rad"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="beta_dot" valueReference="21" causality="output" variability="continuous" initial="calculated" description="d beta / d psi"><Real/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="int_beta" valueReference="22" causality="output" variability="continuous" initial="calculated" description="running integral of beta d psi from 0, rad^2"><Real/></ScalarVariable>
    <!-- 14 --><ScalarVariable name="int_2beta_cos" valueReference="23" causality="output" variability="continuous" initial="calculated" description="running integral of 2 beta cos psi d psi from 0"><Real/></ScalarVariable>
    <!-- 15 --><ScalarVariable name="int_2beta_sin" valueReference="24" causality="output" variability="continuous" initial="calculated" description="running integral of 2 beta sin psi d psi from 0"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
