<!-- included by ../slide_robot.xml (the include path is relative to the main file) -->
<mujoco>
  <body name="wrist" pos="0.4 0 0" euler="0.1 0.2 -0.3">
    <joint name="wrist_ball" type="ball" pos="0.01 0 0" range="0 1.2"/>
    <geom type="sphere" size="0.04"/>
    <body name="tool" pos="0.08 0 0">
      <joint name="tool_slide" type="slide" axis="1 0 0" range="0 0.05"/>
      <geom type="box" size="0.01 0.02 0.03"/>
      <site name="tool_tip" pos="0.05 0 0"/>
    </body>
  </body>
</mujoco>
