<?xml version="1.0"?>
<initialize name="hsv">
  <!-- wings level, heading north at the equator, flight-path angle 0 -->
  <latitude unit="DEG">0.0</latitude>
  <longitude unit="DEG">0.0</longitude>
  <altitude unit="M">20000.0</altitude>
  <mach>10.0</mach>
  <alpha unit="DEG">1.147883723763457</alpha>
  <beta unit="DEG">0.0</beta>
  <gamma unit="DEG">0.0</gamma>
  <phi unit="DEG">0.0</phi>
  <psi unit="DEG">0.0</psi>
</initialize>
