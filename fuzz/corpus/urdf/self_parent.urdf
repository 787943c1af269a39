<robot name="loop">
  <link name="base_link"/>
  <link name="a"/>
  <link name="tool0"/>
  <joint name="j1" type="revolute">
    <parent link="a"/><child link="a"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="fixed"><parent link="a"/><child link="tool0"/></joint>
</robot>
