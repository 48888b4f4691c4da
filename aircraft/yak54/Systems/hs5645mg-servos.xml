<?xml version="1.0"?>
<!--
  HS-5645MG servo chain on aileron, elevator and rudder (thesis Appendix A, "Servo Dynamics
  Block"): 729/(s^2 + 48 s + 729), 23 ms transport delay, dead zone +/-0.1 deg, rate limit
  500 deg/s, servo saturation +/-50 deg; then the surface travel stop +/-25 deg.
  Per surface:  servo input = <surface>-cmd-rad + 25 deg * (JSBSim normalised channels)
                -> second-order filter (bypassed while fcs/servo-trim-bypass = 1)
                -> actuator fcs/<surface>-actuator (rate limit, dead zone, delay, +/-50 deg)
                -> surface stop +/-25 deg -> fcs/<surface>-pos-rad
  The delay is given in seconds (0.0301 s); JSBSim turns it into int(0.0301/dt) buffer frames
  and the buffer delays by one frame less, i.e. 25 ms at dt = 5 ms (see README.md, "Servo").
  Failures: fcs/<surface>-actuator/malfunction/{fail_zero,fail_hardover,fail_stuck}.
-->
<system name="hs5645mg-servos">

  <!-- The linear part of the servo (the second-order filter) is skipped while JSBSim's
       integration is suspended (simulation/dt = 0: trim, run_ic) or while this property is 1
       (harness.airframe.trim_level sets and clears it), so that trim sees the surfaces move
       at once; with the filter in the loop, FGTrim fails at dt = 2.5 ms. -->
  <property value="0"> fcs/servo-trim-bypass </property>
  <property value="0.0"> fcs/aileron-cmd-rad </property>
  <property value="0.0"> fcs/elevator-cmd-rad </property>
  <property value="0.0"> fcs/rudder-cmd-rad </property>

  <channel name="aileron servo">
    <fcs_function name="fcs/aileron-servo-cmd-rad">
      <description> servo input, rad of surface: aileron-cmd-rad + 25 deg x normalised channels </description>
      <function>
        <sum>
          <property> fcs/aileron-cmd-rad </property>
          <product>
            <value> 0.436332312998582 </value>
            <sum>
              <value> 0.0 </value>
              <property> fcs/aileron-cmd-norm </property>
            </sum>
          </product>
        </sum>
      </function>
    </fcs_function>
    <second_order_filter name="fcs/aileron-servo-filter-rad">
      <input> fcs/aileron-servo-cmd-rad </input>
      <c1> 0.0 </c1> <c2> 0.0 </c2> <c3> 729.0 </c3>
      <c4> 1.0 </c4> <c5> 48.0 </c5> <c6> 729.0 </c6>
    </second_order_filter>
    <switch name="fcs/aileron-servo-linear-rad">
      <default value="fcs/aileron-servo-filter-rad"/>
      <test logic="OR" value="fcs/aileron-servo-cmd-rad">
        fcs/servo-trim-bypass GE 0.5
        simulation/dt LT 0.000001
      </test>
    </switch>
    <actuator name="fcs/aileron-actuator">
      <input> fcs/aileron-servo-linear-rad </input>
      <rate_limit> 8.72664625997165 </rate_limit>          <!-- 500 deg/s -->
      <deadband_width> 0.00349065850398866 </deadband_width> <!-- full width 0.2 deg: dead zone +/-0.1 deg -->
      <delay> 0.0301 </delay>                          <!-- seconds; effective int(0.0301/dt) - 1 frames -->
      <clipto> <min> -0.872664625997165 </min> <max> 0.872664625997165 </max> </clipto> <!-- servo +/-50 deg -->
      <output> fcs/aileron-servo-pos-rad </output>
    </actuator>
    <pure_gain name="fcs/aileron-surface">
      <input> fcs/aileron-servo-pos-rad </input>
      <gain> 1.0 </gain>
      <clipto> <min> -0.436332312998582 </min> <max> 0.436332312998582 </max> </clipto> <!-- surface stop +/-25 deg -->
      <output> fcs/aileron-pos-rad </output>
    </pure_gain>
  </channel>

  <channel name="elevator servo">
    <fcs_function name="fcs/elevator-servo-cmd-rad">
      <description> servo input, rad of surface: elevator-cmd-rad + 25 deg x normalised channels </description>
      <function>
        <sum>
          <property> fcs/elevator-cmd-rad </property>
          <product>
            <value> 0.436332312998582 </value>
            <sum>
              <value> 0.0 </value>
              <property> fcs/elevator-cmd-norm </property>
              <property> fcs/pitch-trim-cmd-norm </property>
            </sum>
          </product>
        </sum>
      </function>
    </fcs_function>
    <second_order_filter name="fcs/elevator-servo-filter-rad">
      <input> fcs/elevator-servo-cmd-rad </input>
      <c1> 0.0 </c1> <c2> 0.0 </c2> <c3> 729.0 </c3>
      <c4> 1.0 </c4> <c5> 48.0 </c5> <c6> 729.0 </c6>
    </second_order_filter>
    <switch name="fcs/elevator-servo-linear-rad">
      <default value="fcs/elevator-servo-filter-rad"/>
      <test logic="OR" value="fcs/elevator-servo-cmd-rad">
        fcs/servo-trim-bypass GE 0.5
        simulation/dt LT 0.000001
      </test>
    </switch>
    <actuator name="fcs/elevator-actuator">
      <input> fcs/elevator-servo-linear-rad </input>
      <rate_limit> 8.72664625997165 </rate_limit>          <!-- 500 deg/s -->
      <deadband_width> 0.00349065850398866 </deadband_width> <!-- full width 0.2 deg: dead zone +/-0.1 deg -->
      <delay> 0.0301 </delay>                          <!-- seconds; effective int(0.0301/dt) - 1 frames -->
      <clipto> <min> -0.872664625997165 </min> <max> 0.872664625997165 </max> </clipto> <!-- servo +/-50 deg -->
      <output> fcs/elevator-servo-pos-rad </output>
    </actuator>
    <pure_gain name="fcs/elevator-surface">
      <input> fcs/elevator-servo-pos-rad </input>
      <gain> 1.0 </gain>
      <clipto> <min> -0.436332312998582 </min> <max> 0.436332312998582 </max> </clipto> <!-- surface stop +/-25 deg -->
      <output> fcs/elevator-pos-rad </output>
    </pure_gain>
  </channel>

  <channel name="rudder servo">
    <fcs_function name="fcs/rudder-servo-cmd-rad">
      <description> servo input, rad of surface: rudder-cmd-rad + 25 deg x normalised channels </description>
      <function>
        <sum>
          <property> fcs/rudder-cmd-rad </property>
          <product>
            <value> 0.436332312998582 </value>
            <sum>
              <value> 0.0 </value>
              <property> fcs/rudder-cmd-norm </property>
            </sum>
          </product>
        </sum>
      </function>
    </fcs_function>
    <second_order_filter name="fcs/rudder-servo-filter-rad">
      <input> fcs/rudder-servo-cmd-rad </input>
      <c1> 0.0 </c1> <c2> 0.0 </c2> <c3> 729.0 </c3>
      <c4> 1.0 </c4> <c5> 48.0 </c5> <c6> 729.0 </c6>
    </second_order_filter>
    <switch name="fcs/rudder-servo-linear-rad">
      <default value="fcs/rudder-servo-filter-rad"/>
      <test logic="OR" value="fcs/rudder-servo-cmd-rad">
        fcs/servo-trim-bypass GE 0.5
        simulation/dt LT 0.000001
      </test>
    </switch>
    <actuator name="fcs/rudder-actuator">
      <input> fcs/rudder-servo-linear-rad </input>
      <rate_limit> 8.72664625997165 </rate_limit>          <!-- 500 deg/s -->
      <deadband_width> 0.00349065850398866 </deadband_width> <!-- full width 0.2 deg: dead zone +/-0.1 deg -->
      <delay> 0.0301 </delay>                          <!-- seconds; effective int(0.0301/dt) - 1 frames -->
      <clipto> <min> -0.872664625997165 </min> <max> 0.872664625997165 </max> </clipto> <!-- servo +/-50 deg -->
      <output> fcs/rudder-servo-pos-rad </output>
    </actuator>
    <pure_gain name="fcs/rudder-surface">
      <input> fcs/rudder-servo-pos-rad </input>
      <gain> 1.0 </gain>
      <clipto> <min> -0.436332312998582 </min> <max> 0.436332312998582 </max> </clipto> <!-- surface stop +/-25 deg -->
      <output> fcs/rudder-pos-rad </output>
    </pure_gain>
  </channel>

</system>
