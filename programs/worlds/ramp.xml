<mujoco>
  <!-- a ramp for programs/ramp_track3d.ctl: a plate turned 8 degrees about x, its top face 8 mm
       beyond the stylus (metres, in the tool's start frame; +z towards the work) -->
  <worldbody>
    <geom name="ramp" type="box" size="0.3 0.3 0.01" pos="0 0 0.018" euler="8 0 0" friction="0.1 0.005 0.0001"/>
  </worldbody>
</mujoco>
