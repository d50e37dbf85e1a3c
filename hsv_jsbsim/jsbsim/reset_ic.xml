<?xml version="1.0"?>
<!-- The canonical initial condition of hsv_jsbsim.jsbsim.fdm.reset_initial_condition: loaded into
     an FDM (FGInitialCondition::Load_v2) before every set of initial conditions, it overwrites the
     position (ECEF, on the equator at 0 deg longitude, at the WGS84 semimajor axis), the attitude
     (level, north), the velocity (zero, body frame), the body rates (zero, no attitude_rate), the
     Earth position angle and the terrain elevation, so that what an FDM flew before leaves nothing
     in its initial condition (JSBSim's IC setters keep the wind, the airspeed direction and the
     Euler angles they find).  Not an aircraft's initialisation file: do not edit. -->
<initialize name="hsv_reset" version="2.0">
  <earth_position_angle unit="RAD"> 0.0 </earth_position_angle>
  <elevation unit="FT"> 0.0 </elevation>
  <position frame="ECEF">
    <x unit="FT"> 20925646.32546 </x>
    <y unit="FT"> 0.0 </y>
    <z unit="FT"> 0.0 </z>
  </position>
  <orientation unit="RAD" frame="LOCAL">
    <roll> 0.0 </roll>
    <pitch> 0.0 </pitch>
    <yaw> 0.0 </yaw>
  </orientation>
  <velocity unit="FT/SEC" frame="BODY">
    <x> 0.0 </x>
    <y> 0.0 </y>
    <z> 0.0 </z>
  </velocity>
</initialize>
