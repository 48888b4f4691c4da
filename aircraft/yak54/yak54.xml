<?xml version="1.0"?>
<!--
  30 % scaled YAK-54 research UAV.
  Source: the thesis "Guidance of aerospace vehicles: a sliding mode approach",
  Table 6.1 (mass, inertia) and Appendix A (reference geometry, Tables 1-2 aerodynamic
  derivatives, HS-5645MG servo). Every property, choice and limit is documented in
  aircraft/yak54/README.md.

  Load with plain JSBSim:
    fdm = jsbsim.FGFDMExec("aircraft"); fdm.set_aircraft_path("."); fdm.load_model("yak54")
-->
<fdm_config name="yak54" version="2.0" release="BETA">

  <fileheader>
    <author>yak54-smc-harness project</author>
    <description>30 % scaled YAK-54 UAV: Appendix A 6-DoF model with HS-5645MG servos</description>
    <reference refID="thesis" author="(thesis)" title="Guidance of aerospace vehicles: a sliding mode approach" date=""/>
  </fileheader>

  <!-- Appendix A: S_ref = 1.0126 m^2, b = 2.4162 m, cbar = 0.4408 m.
       The aerodynamic reference point is the CG, so aero moments need no transfer. -->
  <metrics>
    <wingarea unit="M2"> 1.0126 </wingarea>
    <wingspan unit="M"> 2.4162 </wingspan>
    <chord unit="M"> 0.4408 </chord>
    <location name="AERORP" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    <location name="EYEPOINT" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    <location name="VRP" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </metrics>

  <!-- Table 6.1: take-off mass 11 kg; Ixx, Iyy, Izz = 1.36, 2.848, 4.07 kg m^2; Ixz = 0
       (Appendix B: "cross inertial terms are 0"). -->
  <mass_balance>
    <ixx unit="KG*M2"> 1.36 </ixx>
    <iyy unit="KG*M2"> 2.848 </iyy>
    <izz unit="KG*M2"> 4.07 </izz>
    <ixz unit="KG*M2"> 0.0 </ixz>
    <emptywt unit="KG"> 11.0 </emptywt>
    <location name="CG" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    <!-- Empty payload station at the CG: the harness's mass/CG faults set its weight and
         x location (inertia/pointmass-weight-lbs, inertia/pointmass-location-X-inches). -->
    <pointmass name="payload">
      <weight unit="KG"> 0.0 </weight>
      <location unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    </pointmass>
  </mass_balance>

  <!-- Airborne use only: no landing gear. -->
  <ground_reactions/>

  <!-- Thrust: T = throttle * T_static * (1 - V / V_pitch), along the body x axis through the
       CG. T_static = 150 N (33.7212 lbf); V_pitch = 70 m/s (229.659 ft/s) makes
       (dT/dV)/T at 35 m/s equal to the thesis's (CTxu + 2 CTx) / (CTx U1)
       = (-0.1546 + 2*0.0515) / (0.0515 * 35 m/s) = -1/35 (m/s)^-1 (Table 1, Table 8 X_Tu).
       The thrust pitching/yawing terms CmT, CmTalpha, CnTbeta are in the aerodynamics below. -->
  <external_reactions>
    <force name="propeller" frame="BODY" unit="LBS">
      <function>
        <product>
          <property> fcs/throttle-pos-norm </property>
          <value> 33.7212 </value>
          <max>
            <value> 0.0 </value>
            <difference>
              <value> 1.0 </value>
              <quotient> <property> velocities/vt-fps </property> <value> 229.659 </value> </quotient>
            </difference>
          </max>
        </product>
      </function>
      <location unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
      <direction> <x> 1.0 </x> <y> 0.0 </y> <z> 0.0 </z> </direction>
    </force>
  </external_reactions>

  <!-- A zero-power motor gives FGTrim its throttle channel; thrust is the force above. -->
  <propulsion>
    <engine file="throttle-channel">
      <location unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
      <orient unit="DEG"> <roll> 0.0 </roll> <pitch> 0.0 </pitch> <yaw> 0.0 </yaw> </orient>
      <feed> 0 </feed>
      <thruster file="direct">
        <location unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
        <orient unit="DEG"> <roll> 0.0 </roll> <pitch> 0.0 </pitch> <yaw> 0.0 </yaw> </orient>
      </thruster>
    </engine>
  </propulsion>

  <system file="hs5645mg-servos"/>

  <!--
    Appendix A coefficient equations, Tables 1 and 2 (per radian; rates made
    non-dimensional with cbar/2V and b/2V). Forces are in wind axes (DRAG, SIDE, LIFT),
    moments in body axes about the CG. "u/V" is read literally as u_body/V = cos(alpha)cos(beta).
    Each coefficient is multiplied by its aero/uncertainty/*-factor (default 1).
    Induced drag uses the lift coefficient as it acts (after CL-factor), e = 0.85, AR = b^2/S.
  -->
  <aerodynamics>
    <property value="0.0"> aero/Cy0 </property>
    <!-- The linear lift curve the guidance laws design with (Table 1: CL0, CLalpha), read by
         the harness (harness.jsbsim.airframe.airframe_constants) and used by aero/yak54/CL. -->
    <property value="0.1470"> aero/lift-model/CL0 </property>
    <property value="4.5465"> aero/lift-model/CLalpha-per-rad </property>
    <property value="1.0"> aero/uncertainty/CL-factor </property>
    <property value="1.0"> aero/uncertainty/CD-factor </property>
    <property value="1.0"> aero/uncertainty/CY-factor </property>
    <property value="1.0"> aero/uncertainty/Cl-factor </property>
    <property value="1.0"> aero/uncertainty/Cm-factor </property>
    <property value="1.0"> aero/uncertainty/Cn-factor </property>

    <function name="aero/yak54/u-over-V">
      <description> u/V_inf of Appendix A: body-x airspeed over true airspeed </description>
      <product>
        <cos> <property> aero/alpha-rad </property> </cos>
        <cos> <property> aero/beta-rad </property> </cos>
      </product>
    </function>

    <function name="aero/yak54/CL">
      <description> CL = CL0 + CLa a + CLu u/V + CLde de + (CLq q + CLadot adot) cbar/2V (Table 1) </description>
      <product>
        <property> aero/uncertainty/CL-factor </property>
        <sum>
          <property> aero/lift-model/CL0 </property>                                         <!-- CL0 -->
          <product> <property> aero/lift-model/CLalpha-per-rad </property> <property> aero/alpha-rad </property> </product> <!-- CLalpha -->
          <product> <value> 0.0017 </value> <property> aero/yak54/u-over-V </property> </product> <!-- CLu -->
          <product> <value> 0.3792 </value> <property> fcs/elevator-pos-rad </property> </product> <!-- CLde -->
          <product> <value> 5.5046 </value> <property> aero/ci2vel </property> <property> velocities/q-aero-rad_sec </property> </product> <!-- CLq -->
          <product> <value> 1.8918 </value> <property> aero/ci2vel </property> <property> aero/alphadot-rad_sec </property> </product> <!-- CLalphadot -->
        </sum>
      </product>
    </function>

    <function name="aero/yak54/CD">
      <description> CD = CD0 + CDa a + CDu u/V + CDde de + CL^2/(pi e AR) (Table 1), e = 0.85 </description>
      <product>
        <property> aero/uncertainty/CD-factor </property>
        <sum>
          <value> 0.0422 </value>                                                            <!-- CD0 -->
          <product> <value> 0.0863 </value> <property> aero/alpha-rad </property> </product>   <!-- CDalpha -->
          <product> <value> 0.0011 </value> <property> aero/yak54/u-over-V </property> </product> <!-- CDu -->
          <product> <value> 0.0 </value> <property> fcs/elevator-pos-rad </property> </product> <!-- CDde -->
          <!-- 1/(pi e AR), AR = 2.4162^2/1.0126 = 5.7653787, e = 0.85: 1/(pi e AR) = 0.0649536206647 -->
          <product> <value> 0.0649536206647 </value> <property> aero/yak54/CL </property> <property> aero/yak54/CL </property> </product>
        </sum>
      </product>
    </function>

    <function name="aero/yak54/CY">
      <description> CY = CYb b + CYda da + CYdr dr + (CYp p + CYr r) b/2V (Table 2), times CY-factor, plus Cy0 </description>
      <sum>
        <property> aero/Cy0 </property>
        <product>
          <property> aero/uncertainty/CY-factor </property>
          <sum>
            <product> <value> -0.2707 </value> <property> aero/beta-rad </property> </product>   <!-- CYbeta -->
            <product> <value> 0.0 </value> <property> fcs/aileron-pos-rad </property> </product> <!-- CYda -->
            <product> <value> 0.2228 </value> <property> fcs/rudder-pos-rad </property> </product> <!-- CYdr -->
            <product> <value> 0.0194 </value> <property> aero/bi2vel </property> <property> velocities/p-aero-rad_sec </property> </product> <!-- CYp -->
            <product> <value> 0.2531 </value> <property> aero/bi2vel </property> <property> velocities/r-aero-rad_sec </property> </product> <!-- CYr -->
          </sum>
        </product>
      </sum>
    </function>

    <function name="aero/yak54/Cl">
      <description> Cl = Clb b + Clda da + Cldr dr + (Clp p + Clr r) b/2V (Table 2) </description>
      <product>
        <property> aero/uncertainty/Cl-factor </property>
        <sum>
          <product> <value> -0.0220 </value> <property> aero/beta-rad </property> </product>    <!-- Clbeta -->
          <product> <value> 0.3707 </value> <property> fcs/aileron-pos-rad </property> </product> <!-- Clda -->
          <product> <value> 0.0219 </value> <property> fcs/rudder-pos-rad </property> </product>  <!-- Cldr -->
          <product> <value> -0.5858 </value> <property> aero/bi2vel </property> <property> velocities/p-aero-rad_sec </property> </product> <!-- Clp -->
          <product> <value> 0.0743 </value> <property> aero/bi2vel </property> <property> velocities/r-aero-rad_sec </property> </product> <!-- Clr -->
        </sum>
      </product>
    </function>

    <function name="aero/yak54/Cm">
      <description> Cm = Cm0 + Cma a + Cmu u/V + Cmde de + (Cmq q + Cmadot adot) cbar/2V + CmT + CmTa a (Table 1) </description>
      <product>
        <property> aero/uncertainty/Cm-factor </property>
        <sum>
          <value> 0.0001 </value>                                                            <!-- Cm0 -->
          <product> <value> -0.3937 </value> <property> aero/alpha-rad </property> </product>  <!-- Cmalpha -->
          <product> <value> 0.0002 </value> <property> aero/yak54/u-over-V </property> </product> <!-- Cmu -->
          <product> <value> -0.8778 </value> <property> fcs/elevator-pos-rad </property> </product> <!-- Cmde -->
          <product> <value> -16.1064 </value> <property> aero/ci2vel </property> <property> velocities/q-aero-rad_sec </property> </product> <!-- Cmq -->
          <product> <value> -4.3787 </value> <property> aero/ci2vel </property> <property> aero/alphadot-rad_sec </property> </product> <!-- Cmalphadot -->
          <value> 0.0009 </value>                                                            <!-- CmT -->
          <product> <value> 0.0275 </value> <property> aero/alpha-rad </property> </product>   <!-- CmTalpha -->
          <!-- CmTu = 0 (Table 1) -->
        </sum>
      </product>
    </function>

    <function name="aero/yak54/Cn">
      <description> Cn = Cnb b + Cnda da + Cndr dr + (Cnp p + Cnr r) b/2V + CnTb b (Table 2) </description>
      <product>
        <property> aero/uncertainty/Cn-factor </property>
        <sum>
          <product> <value> 0.1052 </value> <property> aero/beta-rad </property> </product>    <!-- Cnbeta -->
          <product> <value> -0.0088 </value> <property> fcs/aileron-pos-rad </property> </product> <!-- Cnda -->
          <product> <value> -0.1003 </value> <property> fcs/rudder-pos-rad </property> </product>  <!-- Cndr -->
          <product> <value> -0.0387 </value> <property> aero/bi2vel </property> <property> velocities/p-aero-rad_sec </property> </product> <!-- Cnp -->
          <product> <value> -0.2890 </value> <property> aero/bi2vel </property> <property> velocities/r-aero-rad_sec </property> </product> <!-- Cnr -->
          <product> <value> -0.0045 </value> <property> aero/beta-rad </property> </product>   <!-- CnTbeta -->
        </sum>
      </product>
    </function>

    <axis name="DRAG">
      <function name="aero/force/drag-lbs">
        <product> <property> aero/qbar-psf </property> <property> metrics/Sw-sqft </property> <property> aero/yak54/CD </property> </product>
      </function>
    </axis>
    <axis name="SIDE">
      <function name="aero/force/side-lbs">
        <product> <property> aero/qbar-psf </property> <property> metrics/Sw-sqft </property> <property> aero/yak54/CY </property> </product>
      </function>
    </axis>
    <axis name="LIFT">
      <function name="aero/force/lift-lbs">
        <product> <property> aero/qbar-psf </property> <property> metrics/Sw-sqft </property> <property> aero/yak54/CL </property> </product>
      </function>
    </axis>
    <axis name="ROLL">
      <function name="aero/moment/roll-lbsft">
        <product> <property> aero/qbar-psf </property> <property> metrics/Sw-sqft </property> <property> metrics/bw-ft </property> <property> aero/yak54/Cl </property> </product>
      </function>
    </axis>
    <axis name="PITCH">
      <function name="aero/moment/pitch-lbsft">
        <product> <property> aero/qbar-psf </property> <property> metrics/Sw-sqft </property> <property> metrics/cbarw-ft </property> <property> aero/yak54/Cm </property> </product>
      </function>
    </axis>
    <axis name="YAW">
      <function name="aero/moment/yaw-lbsft">
        <product> <property> aero/qbar-psf </property> <property> metrics/Sw-sqft </property> <property> metrics/bw-ft </property> <property> aero/yak54/Cn </property> </product>
      </function>
    </axis>
  </aerodynamics>

</fdm_config>
