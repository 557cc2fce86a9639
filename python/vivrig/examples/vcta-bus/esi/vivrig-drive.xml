<?xml version="1.0" encoding="UTF-8"?>
<!-- An ESI file (ETG.2000) for a typical CiA 402 servo drive: a default RxPDO for cyclic
     synchronous velocity, an alternative one for cyclic synchronous position that is not
     assigned by default, and one TxPDO with the mode in force. The emulator presents it
     (`vivrig bus emulate`, its drive-esi option); a rig file names it with
     `esi = "esi/vivrig-drive.xml"` (docs/bus.md, "ESI files"). -->
<EtherCATInfo Version="1.6">
  <Vendor>
    <Id>#x00000F1D</Id>
    <Name>vivrig (emulated devices)</Name>
  </Vendor>
  <Descriptions>
    <Groups>
      <Group><Type>Drives</Type><Name>Drives</Name></Group>
    </Groups>
    <Devices>
      <Device Physics="YY">
        <Type ProductCode="#x04020209" RevisionNo="#x00020000">VR-402-ESI</Type>
        <Name>vivrig servo drive described by its ESI (emulated)</Name>
        <GroupType>Drives</GroupType>
        <Profile><ProfileNo>402</ProfileNo></Profile>
        <Sm DefaultSize="128" StartAddress="#x1000" ControlByte="#x26" Enable="1">MBoxOut</Sm>
        <Sm DefaultSize="128" StartAddress="#x1080" ControlByte="#x22" Enable="1">MBoxIn</Sm>
        <Sm StartAddress="#x1100" ControlByte="#x64" Enable="1">Outputs</Sm>
        <Sm StartAddress="#x1180" ControlByte="#x20" Enable="1">Inputs</Sm>
        <RxPdo Sm="2">
          <Index>#x1600</Index>
          <Name>CSV outputs</Name>
          <Entry><Index>#x6040</Index><SubIndex>0</SubIndex><BitLen>16</BitLen><Name>Controlword</Name><DataType>UINT</DataType></Entry>
          <Entry><Index>#x60FF</Index><SubIndex>0</SubIndex><BitLen>32</BitLen><Name>Target velocity</Name><DataType>DINT</DataType></Entry>
          <Entry><Index>#x6060</Index><SubIndex>0</SubIndex><BitLen>8</BitLen><Name>Modes of operation</Name><DataType>SINT</DataType></Entry>
        </RxPdo>
        <RxPdo Fixed="1">
          <Index>#x1601</Index>
          <Name>CSP outputs</Name>
          <Entry><Index>#x6040</Index><SubIndex>0</SubIndex><BitLen>16</BitLen><Name>Controlword</Name><DataType>UINT</DataType></Entry>
          <Entry><Index>#x607A</Index><SubIndex>0</SubIndex><BitLen>32</BitLen><Name>Target position</Name><DataType>DINT</DataType></Entry>
        </RxPdo>
        <TxPdo Sm="3">
          <Index>#x1A00</Index>
          <Name>Inputs</Name>
          <Entry><Index>#x6041</Index><SubIndex>0</SubIndex><BitLen>16</BitLen><Name>Statusword</Name><DataType>UINT</DataType></Entry>
          <Entry><Index>#x6064</Index><SubIndex>0</SubIndex><BitLen>32</BitLen><Name>Position actual value</Name><DataType>DINT</DataType></Entry>
          <Entry><Index>#x606C</Index><SubIndex>0</SubIndex><BitLen>32</BitLen><Name>Velocity actual value</Name><DataType>DINT</DataType></Entry>
          <Entry><Index>#x603F</Index><SubIndex>0</SubIndex><BitLen>16</BitLen><Name>Error code</Name><DataType>UINT</DataType></Entry>
          <Entry><Index>#x6061</Index><SubIndex>0</SubIndex><BitLen>8</BitLen><Name>Modes of operation display</Name><DataType>SINT</DataType></Entry>
        </TxPdo>
        <Mailbox><CoE SdoInfo="0" PdoAssign="1" PdoConfig="1"/></Mailbox>
        <Dc><OpMode><Name>DC</Name><Desc>DC SYNC0</Desc><AssignActivate>#x0300</AssignActivate></OpMode></Dc>
      </Device>
    </Devices>
  </Descriptions>
</EtherCATInfo>
