<?xml version="1.0" encoding="UTF-8"?>
<!-- An ESI file (ETG.2000) for the emulated 4-channel ±10 V analog input terminal: per channel
     a TxPDO with its status word and its 16-bit value (ETG.5001 objects 0x6000 + 0x10 n). -->
<EtherCATInfo Version="1.6">
  <Vendor>
    <Id>#x00000F1D</Id>
    <Name>vivrig (emulated devices)</Name>
  </Vendor>
  <Descriptions>
    <Devices>
      <Device Physics="YY">
        <Type ProductCode="#x00310004" RevisionNo="#x00010000">VR-AI4-10V</Type>
        <Name>vivrig 4-ch ±10 V input (emulated)</Name>
        <Sm DefaultSize="128" StartAddress="#x1000" ControlByte="#x26" Enable="1">MBoxOut</Sm>
        <Sm DefaultSize="128" StartAddress="#x1080" ControlByte="#x22" Enable="1">MBoxIn</Sm>
        <Sm StartAddress="#x1100" ControlByte="#x64" Enable="0">Outputs</Sm>
        <Sm StartAddress="#x1180" ControlByte="#x20" Enable="1">Inputs</Sm>
        <TxPdo Sm="3"><Index>#x1A00</Index><Name>AI channel 1</Name>
          <Entry><Index>#x6000</Index><SubIndex>1</SubIndex><BitLen>16</BitLen><Name>Status</Name><DataType>UINT</DataType></Entry>
          <Entry><Index>#x6000</Index><SubIndex>17</SubIndex><BitLen>16</BitLen><Name>Value</Name><DataType>INT</DataType></Entry>
        </TxPdo>
        <TxPdo Sm="3"><Index>#x1A01</Index><Name>AI channel 2</Name>
          <Entry><Index>#x6010</Index><SubIndex>1</SubIndex><BitLen>16</BitLen><Name>Status</Name><DataType>UINT</DataType></Entry>
          <Entry><Index>#x6010</Index><SubIndex>17</SubIndex><BitLen>16</BitLen><Name>Value</Name><DataType>INT</DataType></Entry>
        </TxPdo>
        <TxPdo Sm="3"><Index>#x1A02</Index><Name>AI channel 3</Name>
          <Entry><Index>#x6020</Index><SubIndex>1</SubIndex><BitLen>16</BitLen><Name>Status</Name><DataType>UINT</DataType></Entry>
          <Entry><Index>#x6020</Index><SubIndex>17</SubIndex><BitLen>16</BitLen><Name>Value</Name><DataType>INT</DataType></Entry>
        </TxPdo>
        <TxPdo Sm="3"><Index>#x1A03</Index><Name>AI channel 4</Name>
          <Entry><Index>#x6030</Index><SubIndex>1</SubIndex><BitLen>16</BitLen><Name>Status</Name><DataType>UINT</DataType></Entry>
          <Entry><Index>#x6030</Index><SubIndex>17</SubIndex><BitLen>16</BitLen><Name>Value</Name><DataType>INT</DataType></Entry>
        </TxPdo>
        <Mailbox><CoE PdoAssign="1"/></Mailbox>
      </Device>
    </Devices>
  </Descriptions>
</EtherCATInfo>
