<!-- KR C4, RSI 3.x: the ETHERNET object's configuration for `vgrip arm rsi` (copy to
     C:\KRC\ROBOTER\Config\User\Common\SensorInterface\ on the controller). Each value is explained in
     data/rsi/README.md; IP_NUMBER and PORT must match `vgrip arm rsi --bind`. -->
<ROOT>
  <CONFIG>
    <IP_NUMBER>192.168.1.10</IP_NUMBER>
    <PORT>49152</PORT>
    <SENTYPE>ImFree</SENTYPE>
    <ONLYSEND>FALSE</ONLYSEND>
  </CONFIG>
  <SEND>
    <ELEMENTS>
      <ELEMENT TAG="DEF_RIst" TYPE="DOUBLE" INDX="INTERNAL" />
      <ELEMENT TAG="DEF_RSol" TYPE="DOUBLE" INDX="INTERNAL" />
      <ELEMENT TAG="DEF_AIPos" TYPE="DOUBLE" INDX="INTERNAL" />
      <ELEMENT TAG="DEF_ASPos" TYPE="DOUBLE" INDX="INTERNAL" />
      <ELEMENT TAG="DEF_Delay" TYPE="LONG" INDX="INTERNAL" />
      <ELEMENT TAG="Gripper.Closed" TYPE="BOOL" INDX="1" />
      <ELEMENT TAG="Gripper.Holding" TYPE="BOOL" INDX="2" />
      <ELEMENT TAG="Gripper.Opening" TYPE="DOUBLE" INDX="3" />
    </ELEMENTS>
  </SEND>
  <RECEIVE>
    <ELEMENTS>
      <ELEMENT TAG="AK.A1" TYPE="DOUBLE" INDX="1" HOLDON="1" />
      <ELEMENT TAG="AK.A2" TYPE="DOUBLE" INDX="2" HOLDON="1" />
      <ELEMENT TAG="AK.A3" TYPE="DOUBLE" INDX="3" HOLDON="1" />
      <ELEMENT TAG="AK.A4" TYPE="DOUBLE" INDX="4" HOLDON="1" />
      <ELEMENT TAG="AK.A5" TYPE="DOUBLE" INDX="5" HOLDON="1" />
      <ELEMENT TAG="AK.A6" TYPE="DOUBLE" INDX="6" HOLDON="1" />
      <ELEMENT TAG="Grip.Close" TYPE="BOOL" INDX="7" HOLDON="1" />
      <ELEMENT TAG="Halt.Watchdog" TYPE="BOOL" INDX="8" HOLDON="1" />
    </ELEMENTS>
  </RECEIVE>
</ROOT>
