<?xml version='1.0' encoding='UTF-8'?>
<root>
 <tabbed_widget name="Main Window" parent="main_window">
  <Tab containers="1" tab_name="energy">
   <Container>
    <DockSplitter orientation="-" count="4" sizes="0.2500;0.2500;0.2500;0.2500">
     <DockArea name="power per leg (W)">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="30" bottom="0" top="1"/>
       <limitY/>
       <curve name="/scalf/energy/leg_total_power[0]" color="#1f77b4"/>
       <curve name="/scalf/energy/leg_total_power[1]" color="#ff7f0e"/>
       <curve name="/scalf/energy/leg_total_power[2]" color="#2ca02c"/>
       <curve name="/scalf/energy/leg_total_power[3]" color="#d62728"/>
      </plot>
     </DockArea>
     <DockArea name="energy since start (J)">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="30" bottom="0" top="1"/>
       <limitY/>
       <curve name="/scalf/energy/energy" color="#1f77b4"/>
       <curve name="/scalf/energy/supply_energy" color="#ff7f0e"/>
      </plot>
     </DockArea>
     <DockArea name="energy cost (J/m)">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="30" bottom="0" top="1"/>
       <limitY/>
       <curve name="/scalf/energy/energy_cost" color="#1f77b4"/>
       <curve name="/scalf/energy/predicted_energy_cost" color="#ff7f0e"/>
      </plot>
     </DockArea>
     <DockArea name="pump: supply and throttling (W)">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="30" bottom="0" top="1"/>
       <limitY/>
       <curve name="/scalf/energy/supply_power" color="#1f77b4"/>
       <curve name="/scalf/energy/valve_loss_power" color="#ff7f0e"/>
       <curve name="/scalf/energy/leakage_power" color="#2ca02c"/>
       <curve name="/scalf/energy/total_power" color="#d62728"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <Tab containers="1" tab_name="pump and cylinders">
   <Container>
    <DockSplitter orientation="-" count="4" sizes="0.2500;0.2500;0.2500;0.2500">
     <DockArea name="pump energy cost (J/m)">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="30" bottom="0" top="1"/>
       <limitY/>
       <curve name="/scalf/energy/supply_energy_cost" color="#1f77b4"/>
       <curve name="/scalf/energy/predicted_supply_energy_cost" color="#ff7f0e"/>
      </plot>
     </DockArea>
     <DockArea name="hydraulic efficiency">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="30" bottom="0" top="1"/>
       <limitY/>
       <curve name="/scalf/energy/hydraulic_efficiency" color="#1f77b4"/>
      </plot>
     </DockArea>
     <DockArea name="cylinder length (m)">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="30" bottom="0" top="1"/>
       <limitY/>
       <curve name="/scalf/cylinder_states/length[0]" color="#1f77b4"/>
       <curve name="/scalf/cylinder_states/length[1]" color="#ff7f0e"/>
       <curve name="/scalf/cylinder_states/length[2]" color="#2ca02c"/>
       <curve name="/scalf/cylinder_states/length[3]" color="#d62728"/>
       <curve name="/scalf/cylinder_states/length[4]" color="#9467bd"/>
       <curve name="/scalf/cylinder_states/length[5]" color="#8c564b"/>
       <curve name="/scalf/cylinder_states/length[6]" color="#e377c2"/>
       <curve name="/scalf/cylinder_states/length[7]" color="#7f7f7f"/>
      </plot>
     </DockArea>
     <DockArea name="cylinder force (N)">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="30" bottom="0" top="1"/>
       <limitY/>
       <curve name="/scalf/cylinder_states/force[0]" color="#1f77b4"/>
       <curve name="/scalf/cylinder_states/force[1]" color="#ff7f0e"/>
       <curve name="/scalf/cylinder_states/force[2]" color="#2ca02c"/>
       <curve name="/scalf/cylinder_states/force[3]" color="#d62728"/>
       <curve name="/scalf/cylinder_states/force[4]" color="#9467bd"/>
       <curve name="/scalf/cylinder_states/force[5]" color="#8c564b"/>
       <curve name="/scalf/cylinder_states/force[6]" color="#e377c2"/>
       <curve name="/scalf/cylinder_states/force[7]" color="#7f7f7f"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <currentTabIndex index="0"/>
 </tabbed_widget>
 <use_relative_time_offset enabled="1"/>
 <Plugins>
  <plugin ID="ROS2 Topic Subscriber">
   <use_header_stamp value="true"/>
   <discard_large_arrays value="true"/>
   <max_array_size value="100"/>
   <boolean_strings_to_number value="true"/>
   <remove_suffix_from_strings value="true"/>
   <selected_topics value="/scalf/energy;/scalf/cylinder_states"/>
  </plugin>
  <plugin ID="DataLoad ROS2 bags">
   <use_header_stamp value="true"/>
   <discard_large_arrays value="true"/>
   <max_array_size value="100"/>
   <boolean_strings_to_number value="true"/>
   <remove_suffix_from_strings value="true"/>
   <selected_topics value="/scalf/energy;/scalf/cylinder_states"/>
  </plugin>
 </Plugins>
</root>
