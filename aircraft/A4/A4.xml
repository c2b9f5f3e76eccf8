<?xml version="1.0"?>
<?xml-stylesheet type="text/xsl" href="http://jsbsim.sourceforge.net/JSBSim.xsl"?>
<fdm_config name="A-4" version="2.0" release="ALPHA"
   xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
   xsi:noNamespaceSchemaLocation="http://jsbsim.sourceforge.net/JSBSim.xsd">
<!--
  ucav-jsb: a modified copy of JSBSim's aircraft/A4/A4.xml (jsbsim 1.3.3), distributed
  under the GNU Lesser General Public License 2.1 as JSBSim is (LICENSE-JSBSim.txt beside
  this file). Changed by scripts/derive_a4.py: the surfaces' positions are switched to
  ucav-jsb's servos, every aerodynamic term of a surface is multiplied by its
  damage/<surface>-effectiveness, and hinge-moment functions are added (an assumption stated
  in README.md, not A-4 data). The aircraft's own flight control is otherwise unchanged.
-->


 <fileheader>
  <author> Aeromatic v 0.9 </author>
  <filecreationdate>2000-01-01</filecreationdate>
  <version> 0.0 </version>
  <description> Models a A-4. </description>
   <note>
        This model was created using publicly available data, publicly available
        technical reports, textbooks, and guesses. It contains no proprietary or
        restricted data. If this model has been validated at all, it would be
        only to the extent that it seems to "fly right", and that it possibly
        complies with published, publicly known, performance data (maximum speed,
        endurance, etc.). Thus, this model is meant for educational and entertainment
        purposes only.

        This simulation model is not endorsed by the manufacturer. This model is not
        to be sold.
   </note>
 </fileheader>

<!--
  File:     A-4.xml
  Inputs:
    name:          A-4
    type:          single-engine transonic/supersonic fighter
    max weight:    22500.0 lb
    wing span:     27.5 ft
    length:        41.71 ft
    wing area:     260 sq-ft
    gear type:     tricycle
    retractable?:  yes
    # engines:     1
    engine type:   turbine
    engine layout: aft fuselage
    yaw damper?    yes
  Outputs:
    wing loading:  86.54 lb/sq-ft
    CL-alpha:      3.5 per radian
    CL-0:          0.08
    CL-max:        1
    CD-0:          0.021
    K:             0.09

-->

 <metrics>
   <wingarea  unit="FT2">  260.00 </wingarea>
   <wingspan  unit="FT" >   27.50 </wingspan>
   <wing_incidence>          2.00 </wing_incidence>
   <chord     unit="FT" >    9.45 </chord>
   <htailarea unit="FT2">   52.00 </htailarea>
   <htailarm  unit="FT" >   16.68 </htailarm>
   <vtailarea unit="FT2">   31.20 </vtailarea>
   <vtailarm  unit="FT" >   16.68 </vtailarm>
   <location name="AERORP" unit="IN">
     <x> 300.31 </x>
     <y>   0.00 </y>
     <z>   0.00 </z>
   </location>
   <location name="EYEPOINT" unit="IN">
     <x> 100.10 </x>
     <y>   0.00 </y>
     <z>  36.00 </z>
   </location>
   <location name="VRP" unit="IN">
     <x>0</x>
     <y>0</y>
     <z>0</z>
   </location>
 </metrics>

 <mass_balance>
   <ixx unit="SLUG*FT2">      5778 </ixx>
   <iyy unit="SLUG*FT2">     25900 </iyy>
   <izz unit="SLUG*FT2">     20082 </izz>
   <ixy unit="SLUG*FT2">         0 </ixy>
   <ixz unit="SLUG*FT2">         0 </ixz>
   <iyz unit="SLUG*FT2">         0 </iyz>
   <emptywt unit="LBS" >     10250 </emptywt>
   <location name="CG" unit="IN">
     <x> 300.31 </x>
     <y>   0.00 </y>
     <z> -12.51 </z>
   </location>
 </mass_balance>

 <ground_reactions>

  <contact type="BOGEY" name="NOSE">
   <location unit="IN">
     <x>  65.07 </x>
     <y>   0.00 </y>
     <z> -60.06 </z>
   </location>
   <static_friction>  0.80 </static_friction>
   <dynamic_friction> 0.50 </dynamic_friction>
   <rolling_friction> 0.02 </rolling_friction>
   <spring_coeff unit="LBS/FT">       6750.00 </spring_coeff>
   <damping_coeff unit="LBS/FT/SEC">  2250.00 </damping_coeff>
   <max_steer unit="DEG"> 5.00 </max_steer>
   <brake_group>NONE</brake_group>
   <retractable>1</retractable>
 </contact>

  <contact type="BOGEY" name="LEFT_MAIN">
   <location unit="IN">
     <x> 312.32 </x>
     <y> -29.70 </y>
     <z> -60.06 </z>
   </location>
   <static_friction>  0.80 </static_friction>
   <dynamic_friction> 0.50 </dynamic_friction>
   <rolling_friction> 0.02 </rolling_friction>
   <spring_coeff unit="LBS/FT">      22500.00 </spring_coeff>
   <damping_coeff unit="LBS/FT/SEC">  4500.00 </damping_coeff>
   <max_steer unit="DEG">0</max_steer>
   <brake_group>LEFT</brake_group>
   <retractable>1</retractable>
 </contact>

  <contact type="BOGEY" name="RIGHT_MAIN">
   <location unit="IN">
     <x> 312.32 </x>
     <y>  29.70 </y>
     <z> -60.06 </z>
   </location>
   <static_friction>  0.80 </static_friction>
   <dynamic_friction> 0.50 </dynamic_friction>
   <rolling_friction> 0.02 </rolling_friction>
   <spring_coeff unit="LBS/FT">      22500.00 </spring_coeff>
   <damping_coeff unit="LBS/FT/SEC">  4500.00 </damping_coeff>
   <max_steer unit="DEG">0</max_steer>
   <brake_group>RIGHT</brake_group>
   <retractable>1</retractable>
 </contact>

  <contact type="STRUCTURE" name="LEFT_WING">
    <location unit="IN">
     <x> 300.31 </x>
     <y> -13.75 </y>
     <z> -12.51 </z>
    </location>
    <static_friction>  0.80 </static_friction>
    <dynamic_friction> 0.50 </dynamic_friction>
    <spring_coeff unit="LBS/FT">      22500.00 </spring_coeff>
    <damping_coeff unit="LBS/FT/SEC">  4500.00 </damping_coeff>
 </contact>

  <contact type="STRUCTURE" name="RIGHT_WING">
    <location unit="IN">
     <x> 300.31 </x>
     <y>  13.75 </y>
     <z> -12.51 </z>
    </location>
    <static_friction>  0.80 </static_friction>
    <dynamic_friction> 0.50 </dynamic_friction>
    <spring_coeff unit="LBS/FT">      22500.00 </spring_coeff>
    <damping_coeff unit="LBS/FT/SEC">  4500.00 </damping_coeff>
 </contact>

 </ground_reactions>

 <propulsion>

   <engine file="J52">
    <feed>0</feed>
    <thruster file="direct">
     <location unit="IN">
       <x> 440.52 </x>
       <y>   0.00 </y>
       <z>   0.00 </z>
     </location>
     <orient unit="DEG">
       <pitch> 0.00 </pitch>
       <roll>   0.00 </roll>
       <yaw>   0.00 </yaw>
     </orient>
    </thruster>
  </engine>

  <tank type="FUEL" number="0">
     <location unit="IN">
       <x> 300.31 </x>
       <y>   0.00 </y>
       <z> -12.51 </z>
     </location>
     <capacity unit="LBS"> 3000.00 </capacity>
     <contents unit="LBS"> 3000.00 </contents>
  </tank>

 </propulsion>

 <flight_control name="FCS: A-4">
  <!-- ucav-jsb: the inputs Python writes (declared by scripts/import_jsbsim_aircraft.py) -->
  <property value="0">actuators/external</property>
  <property value="0.0">actuators/elevator-pos-rad</property>
  <property value="1.0">damage/elevator-effectiveness</property>
  <property value="1.0">plant/elevator-hinge-scale</property>
  <property value="0.0">plant/elevator-hinge-offset-ftlbf</property>
  <property value="0.0">actuators/left-aileron-pos-rad</property>
  <property value="1.0">damage/left-aileron-effectiveness</property>
  <property value="1.0">plant/left-aileron-hinge-scale</property>
  <property value="0.0">plant/left-aileron-hinge-offset-ftlbf</property>
  <property value="0.0">actuators/rudder-pos-rad</property>
  <property value="1.0">damage/rudder-effectiveness</property>
  <property value="1.0">plant/rudder-hinge-scale</property>
  <property value="0.0">plant/rudder-hinge-offset-ftlbf</property>


  <channel name="Pitch">
   <summer name="Pitch Trim Sum">
      <input>fcs/elevator-cmd-norm</input>
      <input>fcs/pitch-trim-cmd-norm</input>
      <clipto>
        <min> -1 </min>
        <max>  1 </max>
      </clipto>
   </summer>

   <aerosurface_scale name="Elevator Control">
      <input>fcs/pitch-trim-sum</input>
      <range>
        <min> -0.35 </min>
        <max>  0.30 </max>
      </range>
      <output>fcs/elevator-cmd-rad</output>
      <clipto> <min>-0.35</min> <max>0.3</max> </clipto>
   </aerosurface_scale>

  </channel>

  <channel name="Roll">
   <summer name="Roll Trim Sum">
      <input>fcs/aileron-cmd-norm</input>
      <input>fcs/roll-trim-cmd-norm</input>
      <clipto>
        <min> -1 </min>
        <max>  1 </max>
      </clipto>
   </summer>

   <aerosurface_scale name="Left Aileron Control">
      <input>fcs/roll-trim-sum</input>
      <range>
        <min> -0.35 </min>
        <max>  0.35 </max>
      </range>
      <output>fcs/left-aileron-cmd-rad</output>
      <clipto> <min>-0.35</min> <max>0.35</max> </clipto>
   </aerosurface_scale>

   <aerosurface_scale name="Right Aileron Control">
      <input>fcs/roll-trim-sum</input>
      <range>
        <min> -0.35 </min>
        <max>  0.35 </max>
      </range>
      <output>fcs/right-aileron-pos-rad</output>
   </aerosurface_scale>

  </channel>

  <channel name="Yaw">
   <summer name="Rudder Command Sum">
      <input>fcs/rudder-cmd-norm</input>
      <input>fcs/yaw-trim-cmd-norm</input>
      <clipto>
        <min> -0.35 </min>
        <max>  0.35 </max>
      </clipto>
   </summer>

   <scheduled_gain name="Yaw Damper Rate">
      <input>velocities/r-aero-rad_sec</input>
      <table>
        <independentVar lookup="row">velocities/ve-kts</independentVar>
         <tableData>
            30     0.00
            60     2.00
         </tableData>
      </table>
   </scheduled_gain>

   <scheduled_gain name="Yaw Damper Beta">
      <input>aero/beta-rad</input>
      <table>
        <independentVar lookup="row">velocities/ve-kts</independentVar>
        <tableData>
           30     0.00
           60     0.00
        </tableData>
      </table>
   </scheduled_gain>

   <summer name="Yaw Damper Sum">
      <input>fcs/yaw-damper-beta</input>
      <input>fcs/yaw-damper-rate</input>
      <clipto>
        <min> -0.1 </min>
        <max>  0.1 </max>
      </clipto>
   </summer>

   <scheduled_gain name="Yaw Damper Final">
      <input>fcs/yaw-damper-sum</input>
      <table>
        <independentVar lookup="row">velocities/ve-kts</independentVar>
        <tableData>
           30         0.0
           31         1.0
        </tableData>
      </table>
   </scheduled_gain>

   <summer name="Rudder Sum">
      <input>fcs/rudder-command-sum</input>
      <input>fcs/yaw-damper-final</input>
      <clipto>
        <min> -1 </min>
        <max>  1 </max>
      </clipto>
   </summer>

   <aerosurface_scale name="Rudder Control">
      <input>fcs/rudder-sum</input>
      <range>
        <min> -0.35 </min>
        <max>  0.35 </max>
      </range>
      <output>fcs/rudder-cmd-rad</output>
      <clipto> <min>-0.35</min> <max>0.35</max> </clipto>
   </aerosurface_scale>

  </channel>

  <channel name="Flaps">
   <kinematic name="Flaps Control">
     <input>fcs/flap-cmd-norm</input>
     <traverse>
       <setting>
          <position>  0 </position>
          <time>      0 </time>
       </setting>
       <setting>
          <position> 15 </position>
          <time>      4 </time>
       </setting>
       <setting>
          <position> 30 </position>
          <time>      3 </time>
       </setting>
     </traverse>
     <output>fcs/flap-pos-deg</output>
   </kinematic>

  </channel>

  <channel name="Landing Gear">
   <kinematic name="Gear Control">
     <input>gear/gear-cmd-norm</input>
     <traverse>
       <setting>
          <position> 0 </position>
          <time>     0 </time>
       </setting>
       <setting>
          <position> 1 </position>
          <time>     5 </time>
       </setting>
     </traverse>
     <output>gear/gear-pos-norm</output>
   </kinematic>

  </channel>

  <channel name="Speedbrake">
   <kinematic name="Speedbrake Control">
     <input>fcs/speedbrake-cmd-norm</input>
     <traverse>
       <setting>
          <position> 0 </position>
          <time>     0 </time>
       </setting>
       <setting>
          <position> 1 </position>
          <time>     1 </time>
       </setting>
     </traverse>
     <output>fcs/speedbrake-pos-norm</output>
   </kinematic>

  </channel>

   <channel name="ucav-jsb positions">
   <!-- the position the aerodynamics reads: the aircraft's own command while
        actuators/external is 0 (JSBSim's trim), the Python servo's when 1 -->
   <switch name="fcs/elevator-pos-rad">
      <default value="fcs/elevator-cmd-rad"/>
      <test value="actuators/elevator-pos-rad"> actuators/external GE 0.5 </test>
   </switch>
   <switch name="fcs/left-aileron-pos-rad">
      <default value="fcs/left-aileron-cmd-rad"/>
      <test value="actuators/left-aileron-pos-rad"> actuators/external GE 0.5 </test>
   </switch>
   <switch name="fcs/rudder-pos-rad">
      <default value="fcs/rudder-cmd-rad"/>
      <test value="actuators/rudder-pos-rad"> actuators/external GE 0.5 </test>
   </switch>
  </channel>

 </flight_control>

 <aerodynamics>
    <!-- STUB to fill: the hinge model of elevator, written by scripts/import_jsbsim_aircraft.py.
         C_h in the load convention (positive C_h opposes positive deflection), rows the
         deflection in degrees over the servo's travel, columns aero/alpha-deg; then the
         area [ft2] and chord [ft] of its design moment. The check fails while the table
         is zero or the area or chord 0. -->
    <function name="aero/hinge/elevator-pos-deg">
      <description>position of elevator in degrees: the C_h table's rows</description>
      <product> <property>fcs/elevator-pos-rad</property> <value>57.29577951308232</value> </product>
    </function>
    <function name="aero/hinge/elevator-ch">
      <description>STUB: hinge-moment coefficient of elevator, to fill</description>
      <table>
        <independentVar lookup="row">aero/hinge/elevator-pos-deg</independentVar>
        <independentVar lookup="column">aero/alpha-deg</independentVar>
        <tableData>
                  -10        0       10       20       30
         -25 -0.14137 -0.13090 -0.12043 -0.10996 -0.09948
         -20 -0.11519 -0.10472 -0.09425 -0.08378 -0.07330
         -15 -0.08901 -0.07854 -0.06807 -0.05760 -0.04712
         -10 -0.06283 -0.05236 -0.04189 -0.03142 -0.02094
          -5 -0.03665 -0.02618 -0.01571 -0.00524  0.00524
           0 -0.01047  0.00000  0.01047  0.02094  0.03142
           5  0.01571  0.02618  0.03665  0.04712  0.05760
          10  0.04189  0.05236  0.06283  0.07330  0.08378
          15  0.06807  0.07854  0.08901  0.09948  0.10996
          20  0.09425  0.10472  0.11519  0.12566  0.13614
          25  0.12043  0.13090  0.14137  0.15184  0.16232
        </tableData>
      </table>
    </function>
    <function name="aero/hinge/elevator-aero-ftlbf">
      <description>STUB: qbar x area [ft2] x chord [ft] x C_h x effectiveness x the plant's
        hinge scale (ft*lbf); the two values to fill</description>
      <product>
        <property>aero/qbar-psf</property>
        <value>15.600</value>
        <value>1.156</value>
        <property>aero/hinge/elevator-ch</property>
        <property>damage/elevator-effectiveness</property>
        <property>plant/elevator-hinge-scale</property>
      </product>
    </function>
    <function name="aero/hinge/elevator-ftlbf">
      <description>hinge moment of elevator the servo carries: aerodynamic + the plant's
        offset (ft*lbf)</description>
      <sum>
        <property>aero/hinge/elevator-aero-ftlbf</property>
        <property>plant/elevator-hinge-offset-ftlbf</property>
      </sum>
    </function>

    <!-- STUB to fill: the hinge model of left_aileron, written by scripts/import_jsbsim_aircraft.py.
         C_h in the load convention (positive C_h opposes positive deflection), rows the
         deflection in degrees over the servo's travel, columns aero/alpha-deg; then the
         area [ft2] and chord [ft] of its design moment. The check fails while the table
         is zero or the area or chord 0. -->
    <function name="aero/hinge/left-aileron-pos-deg">
      <description>position of left_aileron in degrees: the C_h table's rows</description>
      <product> <property>fcs/left-aileron-pos-rad</property> <value>57.29577951308232</value> </product>
    </function>
    <function name="aero/hinge/left-aileron-ch">
      <description>STUB: hinge-moment coefficient of left_aileron, to fill</description>
      <table>
        <independentVar lookup="row">aero/hinge/left-aileron-pos-deg</independentVar>
        <independentVar lookup="column">aero/alpha-deg</independentVar>
        <tableData>
                  -10        0       10       20       30
         -25 -0.16144 -0.15272 -0.14399 -0.13526 -0.12654
         -20 -0.13090 -0.12217 -0.11345 -0.10472 -0.09599
         -15 -0.10036 -0.09163 -0.08290 -0.07418 -0.06545
         -10 -0.06981 -0.06109 -0.05236 -0.04363 -0.03491
          -5 -0.03927 -0.03054 -0.02182 -0.01309 -0.00436
           0 -0.00873  0.00000  0.00873  0.01745  0.02618
           5  0.02182  0.03054  0.03927  0.04800  0.05672
          10  0.05236  0.06109  0.06981  0.07854  0.08727
          15  0.08290  0.09163  0.10036  0.10908  0.11781
          20  0.11345  0.12217  0.13090  0.13963  0.14835
          25  0.14399  0.15272  0.16144  0.17017  0.17890
        </tableData>
      </table>
    </function>
    <function name="aero/hinge/left-aileron-aero-ftlbf">
      <description>STUB: qbar x area [ft2] x chord [ft] x C_h x effectiveness x the plant's
        hinge scale (ft*lbf); the two values to fill</description>
      <product>
        <property>aero/qbar-psf</property>
        <value>12.994</value>
        <value>2.362</value>
        <property>aero/hinge/left-aileron-ch</property>
        <property>damage/left-aileron-effectiveness</property>
        <property>plant/left-aileron-hinge-scale</property>
      </product>
    </function>
    <function name="aero/hinge/left-aileron-ftlbf">
      <description>hinge moment of left_aileron the servo carries: aerodynamic + the plant's
        offset (ft*lbf)</description>
      <sum>
        <property>aero/hinge/left-aileron-aero-ftlbf</property>
        <property>plant/left-aileron-hinge-offset-ftlbf</property>
      </sum>
    </function>

    <!-- STUB to fill: the hinge model of rudder, written by scripts/import_jsbsim_aircraft.py.
         C_h in the load convention (positive C_h opposes positive deflection), rows the
         deflection in degrees over the servo's travel, columns aero/beta-deg; then the
         area [ft2] and chord [ft] of its design moment. The check fails while the table
         is zero or the area or chord 0. -->
    <function name="aero/hinge/rudder-pos-deg">
      <description>position of rudder in degrees: the C_h table's rows</description>
      <product> <property>fcs/rudder-pos-rad</property> <value>57.29577951308232</value> </product>
    </function>
    <function name="aero/hinge/rudder-ch">
      <description>STUB: hinge-moment coefficient of rudder, to fill</description>
      <table>
        <independentVar lookup="row">aero/hinge/rudder-pos-deg</independentVar>
        <independentVar lookup="column">aero/beta-deg</independentVar>
        <tableData>
                  -20      -10        0       10       20
         -25 -0.12217 -0.13090 -0.13963 -0.14835 -0.15708
         -20 -0.09425 -0.10297 -0.11170 -0.12043 -0.12915
         -15 -0.06632 -0.07505 -0.08378 -0.09250 -0.10123
         -10 -0.03840 -0.04712 -0.05585 -0.06458 -0.07330
          -5 -0.01047 -0.01920 -0.02793 -0.03665 -0.04538
           0  0.01745  0.00873  0.00000 -0.00873 -0.01745
           5  0.04538  0.03665  0.02793  0.01920  0.01047
          10  0.07330  0.06458  0.05585  0.04712  0.03840
          15  0.10123  0.09250  0.08378  0.07505  0.06632
          20  0.12915  0.12043  0.11170  0.10297  0.09425
          25  0.15708  0.14835  0.13963  0.13090  0.12217
        </tableData>
      </table>
    </function>
    <function name="aero/hinge/rudder-aero-ftlbf">
      <description>STUB: qbar x area [ft2] x chord [ft] x C_h x effectiveness x the plant's
        hinge scale (ft*lbf); the two values to fill</description>
      <product>
        <property>aero/qbar-psf</property>
        <value>9.360</value>
        <value>1.530</value>
        <property>aero/hinge/rudder-ch</property>
        <property>damage/rudder-effectiveness</property>
        <property>plant/rudder-hinge-scale</property>
      </product>
    </function>
    <function name="aero/hinge/rudder-ftlbf">
      <description>hinge moment of rudder the servo carries: aerodynamic + the plant's
        offset (ft*lbf)</description>
      <sum>
        <property>aero/hinge/rudder-aero-ftlbf</property>
        <property>plant/rudder-hinge-offset-ftlbf</property>
      </sum>
    </function>


  <axis name="LIFT">

    <function name="aero/coefficient/CLalpha">
      <description>Lift_due_to_alpha</description>
      <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <table>
            <independentVar lookup="row">aero/alpha-rad</independentVar>
            <tableData>
              -0.20 -0.620
               0.00  0.080
               0.26  1.000
               0.60  0.448
            </tableData>
          </table>
      </product>
    </function>

    <function name="aero/coefficient/dCLflap">
       <description>Delta_Lift_due_to_flaps</description>
       <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>fcs/flap-pos-deg</property>
           <value> 0.01167 </value>
       </product>
    </function>

    <function name="aero/coefficient/dCLsb">
       <description>Delta_Lift_due_to_speedbrake</description>
       <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>fcs/speedbrake-pos-norm</property>
           <value>0</value>
       </product>
    </function>

    <function name="aero/coefficient/CLde">
       <description>Lift_due_to_Elevator_Deflection</description>
       <product><property>damage/elevator-effectiveness</property>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>fcs/elevator-pos-rad</property>
           <value>0.2</value>
       </product>
    </function>

  </axis>

  <axis name="DRAG">

    <function name="aero/coefficient/CD0">
       <description>Drag_at_zero_lift</description>
       <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <table>
            <independentVar lookup="row">aero/alpha-rad</independentVar>
            <tableData>
             -1.57       1.500
             -0.26    0.027
              0.00    0.021
              0.26    0.027
              1.57       1.500
            </tableData>
          </table>
       </product>
    </function>

    <function name="aero/coefficient/CDi">
       <description>Induced_drag</description>
         <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>aero/cl-squared</property>
           <value>0.09</value>
         </product>
    </function>

    <function name="aero/coefficient/CDmach">
       <description>Drag_due_to_mach</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <table>
            <independentVar lookup="row">velocities/mach</independentVar>
            <tableData>
                0.00      0.000
                0.81      0.000
                1.10      0.023
                1.80      0.015
            </tableData>
          </table>
        </product>
    </function>

    <function name="aero/coefficient/CDflap">
       <description>Drag_due_to_flaps</description>
         <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>fcs/flap-pos-deg</property>
           <value> 0.00267 </value>
         </product>
    </function>

    <function name="aero/coefficient/CDgear">
       <description>Drag_due_to_gear</description>
         <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>gear/gear-pos-norm</property>
           <value>0.02</value>
         </product>
    </function>

    <function name="aero/coefficient/CDsb">
       <description>Drag_due_to_speedbrakes</description>
         <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>fcs/speedbrake-pos-norm</property>
           <value>0.021</value>
         </product>
    </function>

    <function name="aero/coefficient/CDbeta">
       <description>Drag_due_to_sideslip</description>
       <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <table>
            <independentVar lookup="row">aero/beta-rad</independentVar>
            <tableData>
              -1.57       1.230
              -0.26    0.050
               0.00       0.000
               0.26    0.050
               1.57       1.230
            </tableData>
          </table>
       </product>
    </function>

    <function name="aero/coefficient/CDde">
       <description>Drag_due_to_Elevator_Deflection</description>
       <product><property>damage/elevator-effectiveness</property>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>fcs/mag-elevator-pos-rad</property>
           <value>0.04</value>
       </product>
    </function>

  </axis>

  <axis name="SIDE">

    <function name="aero/coefficient/CYb">
       <description>Side_force_due_to_beta</description>
       <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>aero/beta-rad</property>
           <value>-1</value>
       </product>
    </function>

  </axis>

  <axis name="ROLL">

    <function name="aero/coefficient/Clb">
       <description>Roll_moment_due_to_beta</description>
       <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>metrics/bw-ft</property>
           <property>aero/beta-rad</property>
           <value>-0.1</value>
       </product>
    </function>

    <function name="aero/coefficient/Clp">
       <description>Roll_moment_due_to_roll_rate</description>
       <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>metrics/bw-ft</property>
           <property>aero/bi2vel</property>
           <property>velocities/p-aero-rad_sec</property>
           <value>-0.4</value>
       </product>
    </function>

    <function name="aero/coefficient/Clr">
       <description>Roll_moment_due_to_yaw_rate</description>
       <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>metrics/bw-ft</property>
           <property>aero/bi2vel</property>
           <property>velocities/r-aero-rad_sec</property>
           <value>0.15</value>
       </product>
    </function>

    <function name="aero/coefficient/Clda">
       <description>Roll_moment_due_to_aileron</description>
       <product><property>damage/left-aileron-effectiveness</property>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>fcs/left-aileron-pos-rad</property>
          <table>
            <independentVar lookup="row">velocities/mach</independentVar>
            <tableData>
              0.0    0.110
              2.0    0.037
            </tableData>
          </table>
       </product>
    </function>

    <function name="aero/coefficient/Cldr">
       <description>Roll_moment_due_to_rudder</description>
       <product><property>damage/rudder-effectiveness</property>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>metrics/bw-ft</property>
           <property>fcs/rudder-pos-rad</property>
           <value>0.01</value>
       </product>
    </function>

  </axis>

  <axis name="PITCH">

    <function name="aero/coefficient/Cmalpha">
       <description>Pitch_moment_due_to_alpha</description>
       <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>metrics/cbarw-ft</property>
           <property>aero/alpha-rad</property>
           <value>-0.38</value>
       </product>
    </function>

    <function name="aero/coefficient/Cmde">
       <description>Pitch_moment_due_to_elevator</description>
       <product><property>damage/elevator-effectiveness</property>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/cbarw-ft</property>
          <property>fcs/elevator-pos-rad</property>
          <table>
            <independentVar lookup="row">velocities/mach</independentVar>
            <tableData>
              0.0     -0.500
              2.0     -0.200
            </tableData>
          </table>
       </product>
    </function>

    <function name="aero/coefficient/Cmq">
       <description>Pitch_moment_due_to_pitch_rate</description>
       <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>metrics/cbarw-ft</property>
           <property>aero/ci2vel</property>
           <property>velocities/q-aero-rad_sec</property>
           <value>-3.6</value>
       </product>
    </function>

    <function name="aero/coefficient/Cmadot">
       <description>Pitch_moment_due_to_alpha_rate</description>
       <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>metrics/cbarw-ft</property>
           <property>aero/ci2vel</property>
           <property>aero/alphadot-rad_sec</property>
           <value>-1.1</value>
       </product>
    </function>

  </axis>

  <axis name="YAW">

    <function name="aero/coefficient/Cnb">
       <description>Yaw_moment_due_to_beta</description>
       <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>metrics/bw-ft</property>
           <property>aero/beta-rad</property>
           <value>0.12</value>
       </product>
    </function>

    <function name="aero/coefficient/Cnr">
       <description>Yaw_moment_due_to_yaw_rate</description>
       <product>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>metrics/bw-ft</property>
           <property>aero/bi2vel</property>
           <property>velocities/r-aero-rad_sec</property>
           <value>-0.15</value>
       </product>
    </function>

    <function name="aero/coefficient/Cndr">
       <description>Yaw_moment_due_to_rudder</description>
       <product><property>damage/rudder-effectiveness</property>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>metrics/bw-ft</property>
           <property>fcs/rudder-pos-rad</property>
           <value>-0.1</value>
       </product>
    </function>

    <function name="aero/coefficient/Cnda">
       <description>Adverse_yaw</description>
       <product><property>damage/left-aileron-effectiveness</property>
           <property>aero/qbar-psf</property>
           <property>metrics/Sw-sqft</property>
           <property>metrics/bw-ft</property>
           <property>fcs/left-aileron-pos-rad</property>
           <value>0</value>
       </product>
    </function>

  </axis>

 </aerodynamics>

</fdm_config>
