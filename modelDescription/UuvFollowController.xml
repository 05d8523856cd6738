<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="UuvFollowController" guid="{3a52bd73-af9c-3cd3-ed17-88000b0d908a}" description="A practical tracking controller for the underactuated UUV of Xu, Wang, Zhang (2015), not in the paper: target estimate from position samples (a Kalman filter) or acoustic fixes (a bank of motion models, its jumps smoothed into the reference), saturated kinematic loop with integral action, bow-first heading, actuator limits" version="1.0.0" generationTool="uuv-fmi 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="UuvFollowController" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="kg/s">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="kg/m">
      <BaseUnit kg="1" m="-1"/>
    </Unit>
    <Unit name="kg.m2/s">
      <BaseUnit kg="1" m="2" s="-1"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="1/s2">
      <BaseUnit s="-2"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="kg/s2">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="kg.m2/s2">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="m2/s5">
      <BaseUnit m="2" s="-5"/>
    </Unit>
    <Unit name="m2.s">
      <BaseUnit m="2" s="1"/>
    </Unit>
    <Unit name="m2/s9">
      <BaseUnit m="2" s="-9"/>
    </Unit>
    <Unit name="m2/s3">
      <BaseUnit m="2" s="-3"/>
    </Unit>
    <Unit name="rad2/s3">
      <BaseUnit s="-3" rad="2"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Messages that come with status fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages that come with status fmi2Discard (a step the model could not complete)"/>
    <Category name="logStatusError" description="Messages that come with status fmi2Error (refused calls and arguments, model failures)"/>
    <Category name="logStatusFatal" description="Messages that come with status fmi2Fatal (a caught internal panic)"/>
    <Category name="logCalls" description="Debug: every FMI function call (only when named in SetDebugLogging)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="300.0" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="m" valueReference="0" description="Nominal model: mass m, Table 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="185.0" unit="kg" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="I_z" valueReference="1" description="Nominal model: moment of inertia I_z, Table 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="50.0" unit="kg.m2" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="X_udot" valueReference="2" description="Nominal model: surge added mass X_udot (SNAME, negative; Table 1 '230' read as -30)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-30.0" unit="kg"/>
    </ScalarVariable>
    <ScalarVariable name="Y_vdot" valueReference="3" description="Nominal model: sway added mass Y_vdot (SNAME, negative; Table 1 '280' read as -80)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-80.0" unit="kg"/>
    </ScalarVariable>
    <ScalarVariable name="N_rdot" valueReference="4" description="Nominal model: yaw added inertia N_rdot (SNAME, negative; Table 1 '230' read as -30)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-30.0" unit="kg.m2"/>
    </ScalarVariable>
    <ScalarVariable name="X_u" valueReference="5" description="Nominal model: surge linear drag X_u, Table 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="70.0" unit="kg/s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="X_uu" valueReference="6" description="Nominal model: surge quadratic drag X_u|u|, Table 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="100.0" unit="kg/m" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="Y_v" valueReference="7" description="Nominal model: sway linear drag Y_v, Table 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="100.0" unit="kg/s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="Y_vv" valueReference="8" description="Nominal model: sway quadratic drag Y_v|v|, Table 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="200.0" unit="kg/m" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="N_r" valueReference="9" description="Nominal model: yaw linear drag N_r, Table 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="50.0" unit="kg.m2/s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="N_rr" valueReference="10" description="Nominal model: yaw quadratic drag N_r|r|, Table 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="100.0" unit="kg.m2" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="target_input" valueReference="11" description="How x_r, y_r arrive: 0 samples of the target position at every communication point; 1 acoustic fixes, measured at the time t_fix (MotherSubmarine's x_fix, y_fix, t_fix)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="k_p" valueReference="12" description="Position gain k_p of the desired velocity w = v_t - k_p sigma(e) - k_i zeta" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5" unit="1/s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="e_0" valueReference="13" description="Scale e_0 of the smooth saturation sigma(e) = e / sqrt(1 + |e|^2/e_0^2); |k_p sigma| &lt;= k_p e_0" causality="parameter" variability="fixed" initial="exact">
      <Real start="2.4" unit="m" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="k_i" valueReference="14" description="Integral gain k_i on the position error" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0625" unit="1/s2" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="w_i_max" valueReference="15" description="Bound on |k_i zeta|, the integral's share of w" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5" unit="m/s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="k_u" valueReference="16" description="Surge speed gain k_u in tau_u = m11 (u_d' - k_u u_e) + ..." causality="parameter" variability="fixed" initial="exact">
      <Real start="2.0" unit="1/s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="gamma_u" valueReference="17" description="Surge integral gain, b_u' = -gamma_u u_e" causality="parameter" variability="fixed" initial="exact">
      <Real start="215.0" unit="kg/s2" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="b_u_max" valueReference="18" description="Bound on the surge integral compensation |b_u|" causality="parameter" variability="fixed" initial="exact">
      <Real start="2000.0" unit="N" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="k_psi" valueReference="19" description="Heading gain k_psi in r_d = psi_d' - k_psi (psi - psi_d)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.5" unit="1/s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="k_r" valueReference="20" description="Yaw-rate gain k_r in tau_r = m33 (r_d' - k_r r_e) + ..." causality="parameter" variability="fixed" initial="exact">
      <Real start="4.0" unit="1/s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="gamma_r" valueReference="21" description="Yaw integral gain, b_r' = -gamma_r r_e" causality="parameter" variability="fixed" initial="exact">
      <Real start="320.0" unit="kg.m2/s2" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="b_r_max" valueReference="22" description="Bound on the yaw integral compensation |b_r|" causality="parameter" variability="fixed" initial="exact">
      <Real start="1000.0" unit="N.m" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="r_max" valueReference="23" description="Bound on the commanded yaw rate |r_d| (also bounded by the yaw authority, see yaw_margin)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5" unit="rad/s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="u_min" valueReference="24" description="Below this speed of w, divisions by |w| use it instead" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.2" unit="m/s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="t_beta" valueReference="25" description="Time constant of the low-pass filter on the sideslip asin(v/|w|) that psi_d compensates" causality="parameter" variability="fixed" initial="exact">
      <Real start="2.0" unit="s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="tau_u_max" valueReference="26" description="Actuator limit |tau_u| &lt;= tau_u_max" causality="parameter" variability="fixed" initial="exact">
      <Real start="8000.0" unit="N" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="tau_r_max" valueReference="27" description="Actuator limit |tau_r| &lt;= tau_r_max" causality="parameter" variability="fixed" initial="exact">
      <Real start="2100.0" unit="N.m" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q_jerk" valueReference="28" description="Target estimator: density q of the white jerk of its constant-acceleration model" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0001" unit="m2/s5" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="fix_sigma" valueReference="29" description="Target estimator: standard deviation of a fix per axis (target_input = 1)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5" unit="m" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="r_psd" valueReference="30" description="Target estimator: noise density of the samples (target_input = 0): variance r_psd / h per sample" causality="parameter" variability="fixed" initial="exact">
      <Real start="1e-6" unit="m2.s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_cross" valueReference="31" description="With fixes: bandwidth of the triple pole through which the cross-track part of each jump of the estimate comes into the reference x_ref, y_ref" causality="parameter" variability="fixed" initial="exact">
      <Real start="2.0" unit="rad/s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_along" valueReference="32" description="With fixes: bandwidth of the triple pole through which the along-track part of each jump of the estimate comes into the reference x_ref, y_ref" causality="parameter" variability="fixed" initial="exact">
      <Real start="3.0" unit="rad/s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="mm_q_smooth" valueReference="33" description="With fixes: estimator bank, the quiet polynomial model (order 5 per axis): density of its white noise on the 5th derivative" causality="parameter" variability="fixed" initial="exact">
      <Real start="1e-10" unit="m2/s9" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="mm_q_lively" valueReference="34" description="With fixes: estimator bank, the lively constant-acceleration model: density of its white jerk" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.001" unit="m2/s5" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="mm_q_speed" valueReference="35" description="With fixes: estimator bank, the coordinated-turn model: density of the white noise on the speed's rate" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.01" unit="m2/s3" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="mm_q_turn" valueReference="36" description="With fixes: estimator bank, the coordinated-turn model: density of the white noise on the turn rate's rate" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0001" unit="rad2/s3" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="mm_memory" valueReference="37" description="With fixes: estimator bank, the time over which the models' past likelihoods are forgotten" causality="parameter" variability="fixed" initial="exact">
      <Real start="60.0" unit="s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="x_r" valueReference="38" description="Mother submarine: position x_r (earth frame), a sample or the newest acoustic fix" causality="input" variability="continuous">
      <Real start="0.0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y_r" valueReference="39" description="Mother submarine: position y_r (earth frame), a sample or the newest acoustic fix" causality="input" variability="continuous">
      <Real start="0.0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="t_fix" valueReference="40" description="With acoustic fixes (target_input = 1): the time at which the fix x_r, y_r was measured; negative before the first fix" causality="input" variability="continuous">
      <Real start="-1.0" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="41" description="Vehicle: position x (earth frame)" causality="input" variability="continuous">
      <Real start="0.0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="42" description="Vehicle: position y (earth frame)" causality="input" variability="continuous">
      <Real start="0.0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="psi" valueReference="43" description="Vehicle: heading psi" causality="input" variability="continuous">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="u" valueReference="44" description="Vehicle: surge speed u (body frame)" causality="input" variability="continuous">
      <Real start="0.0" unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="v" valueReference="45" description="Vehicle: sway speed v (body frame)" causality="input" variability="continuous">
      <Real start="0.0" unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="r" valueReference="46" description="Vehicle: yaw rate r" causality="input" variability="continuous">
      <Real start="0.0" unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="tau_u" valueReference="47" description="Surge force tau_u, within the actuator limit" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="tau_r" valueReference="48" description="Yaw moment tau_r, within the actuator limit" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="x_t" valueReference="49" description="Diagnostic: estimated target position x, the estimator's own (0 before the first sample or fix)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y_t" valueReference="50" description="Diagnostic: estimated target position y, the estimator's own (0 before the first sample or fix)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="x_dot_t" valueReference="51" description="Diagnostic: estimated target velocity x', the estimator's own" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="y_dot_t" valueReference="52" description="Diagnostic: estimated target velocity y', the estimator's own" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="x_ref" valueReference="53" description="Diagnostic: position x of the reference the law follows: the estimate x_t, with fixes plus the correction that smooths its jumps (0 before the first sample or fix)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y_ref" valueReference="54" description="Diagnostic: position y of the reference the law follows: the estimate y_t, with fixes plus the correction that smooths its jumps (0 before the first sample or fix)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="x_dot_ref" valueReference="55" description="Diagnostic: velocity x' of the reference the law follows, fed forward in w" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="y_dot_ref" valueReference="56" description="Diagnostic: velocity y' of the reference the law follows, fed forward in w" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="chi_d" valueReference="57" description="Diagnostic: course of the desired velocity w" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="w" valueReference="58" description="Diagnostic: speed |w| of the desired velocity" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="x_e" valueReference="59" description="Diagnostic: position error towards the target estimate, body x, as eq. (12)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y_e" valueReference="60" description="Diagnostic: position error towards the target estimate, body y, as eq. (12)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="psi_d" valueReference="61" description="Diagnostic: desired heading psi_d = chi_d - beta_f, beta_f the low-passed sideslip asin(v/|w|)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="psi_e" valueReference="62" description="Diagnostic: heading error psi - psi_d" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="u_d" valueReference="63" description="Diagnostic: desired surge speed u_d, the body-x component of w" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="u_e" valueReference="64" description="Diagnostic: surge speed error u - u_d" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="u_d_dot" valueReference="65" description="Diagnostic: u_d' as used in tau_u" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="r_d" valueReference="66" description="Diagnostic: desired yaw rate r_d = psi_d' - k_psi psi_e, bounded smoothly by r_max" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="r_e" valueReference="67" description="Diagnostic: yaw rate error r - r_d" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="r_d_dot" valueReference="68" description="Diagnostic: r_d' as used in tau_r, -k_psi (r - psi_d')" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="b_u" valueReference="69" description="Diagnostic: the surge integral compensation b_u" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="b_r" valueReference="70" description="Diagnostic: the yaw integral compensation b_r" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_margin" valueReference="71" description="Share of tau_r_max that the nominal model's sway-yaw moment (m22 - m11) u v may take: the surge speed and the yaw rate the law asks for are bounded to keep it inside (a large value leaves only the actuator limit)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8" unit="1" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="u_catch" valueReference="72" description="Catch-up margin: the desired surge speed stays below the speed of the reference the law follows (x_dot_ref, y_dot_ref) plus u_catch" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0" unit="m/s" min="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="sigma_pursuit" valueReference="73" description="Standard deviation of the estimate's position at which the law pursues it with half its weight: the integral, the heading gain's upper half and the sideslip compensation are weighed by s_0^2 / (s_0^2 + s_p^2)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1" unit="m" min="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="48" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="49" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="50" dependencies="39 40 41"/>
      <Unknown index="51" dependencies="39 40 41"/>
      <Unknown index="52" dependencies="39 40 41"/>
      <Unknown index="53" dependencies="39 40 41"/>
      <Unknown index="54" dependencies="39 40 41"/>
      <Unknown index="55" dependencies="39 40 41"/>
      <Unknown index="56" dependencies="39 40 41"/>
      <Unknown index="57" dependencies="39 40 41"/>
      <Unknown index="58" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="59" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="60" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="61" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="62" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="63" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="64" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="65" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="66" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="67" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="68" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="69" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="70" dependencies="39 40 41 42 43 44 45 46 47"/>
      <Unknown index="71" dependencies="39 40 41 42 43 44 45 46 47"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="48" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="49" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="50" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="51" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="52" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="53" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="54" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="55" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="56" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="57" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="58" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="59" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="60" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="61" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="62" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="63" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="64" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="65" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="66" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="67" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="68" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="69" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="70" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
      <Unknown index="71" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 72 73 74"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
