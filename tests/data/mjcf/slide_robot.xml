<!-- A gantry robot written for manikin's tests (see README.md): slide joints (alone and mixed
     with a hinge in one body), a ball wrist with a range, an include, a <frame>, radian angles,
     a mixed-case eulerseq and every orientation attribute (quat, axisangle, euler, xyaxes,
     zaxis). Two top-level bodies, so manikin adds a fixed "world" root. -->
<mujoco model="slide_robot">
  <compiler angle="radian" eulerseq="zYx" autolimits="true"/>
  <default>
    <joint damping="0.5"/>
    <default class="rail"><joint type="slide" axis="1 0 0" range="-0.5 0.5"/></default>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0.1" euler="0.3 -0.2 0.1">
      <geom type="box" size="0.3 0.3 0.05"/>
      <body name="carriage" pos="0 0 0.1">
        <joint name="rail_x" class="rail"/>
        <geom type="box" size="0.1 0.1 0.05"/>
        <body name="column" pos="0.05 0 0.05" axisangle="0 0 1 0.5">
          <joint name="lift" type="slide" axis="0 0 1" range="0 0.8" ref="0.1"/>
          <joint name="column_turn" type="hinge" pos="0 0.02 0" axis="0 0 1" range="-2 2"/>
          <geom type="cylinder" size="0.04 0.3" pos="0 0 0.3"/>
          <frame pos="0 0 0.6" xyaxes="0 1 0 -1 0 0">
            <body name="arm" pos="0.1 0 0" zaxis="0 1 1">
              <joint name="shoulder" axis="0 1 0" pos="0 0 -0.05" range="-1.5 1.5" ref="0.2"/>
              <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.03"/>
              <include file="parts/wrist.xml"/>
            </body>
          </frame>
        </body>
      </body>
    </body>
    <body name="cart" pos="1 0 0" quat="0.9 0 0 0.3">
      <joint name="cart_x" type="slide" axis="1 1 0"/>
      <joint name="cart_y" type="slide" axis="0 1 0"/>
      <joint name="cart_yaw" axis="0 0 1" pos="0.1 0 0"/>
      <geom type="box" size="0.1 0.1 0.1"/>
      <site name="cart_mark" pos="0 0 0.1"/>
    </body>
  </worldbody>
  <equality>
    <joint joint1="cart_x" joint2="cart_y"/>
  </equality>
</mujoco>
