<PlusConfiguration version="2.3">
  <!--
    MTFluoroNav replay with PlusServer itself (Docs/OpenIGTLink.md): a recorded session
    (Plus sequence file, e.g. one written by the VirtualCapture device of
    PlusDeviceSet_Server_MTFN_Epiphan_NDIAurora.xml) played back by a SavedDataSource and
    broadcast under the same names as in the room: Image_Reference, NeedleToTracker,
    StylusToTracker, ReferenceToTracker. `mtfn serve SESSION.igs.mha` does the same without
    Plus. Put the file in Plus's image directory or give an absolute SequenceFile path.
  -->
  <DataCollection StartupDelaySec="1.0">
    <DeviceSet
      Name="MTFluoroNav: replay of a recorded session"
      Description="SavedDataSource broadcasting a recorded C-arm monitor + Aurora session over OpenIGTLink" />

    <Device
      Id="ReplayDevice"
      Type="SavedDataSource"
      SequenceFile="MTFluoroNavSession.igs.mha"
      UseData="IMAGE_AND_TRANSFORM"
      UseOriginalTimestamps="TRUE"
      RepeatEnabled="TRUE"
      AcquisitionRate="30"
      LocalTimeOffsetSec="0.0"
      ToolReferenceFrame="Tracker">
      <DataSources>
        <DataSource Type="Video" Id="Video" PortUsImageOrientation="MF" />
      </DataSources>
      <OutputChannels>
        <OutputChannel Id="TrackedVideoStream" VideoDataSourceId="Video" />
      </OutputChannels>
    </Device>
  </DataCollection>

  <CoordinateDefinitions>
    <Transform From="Image" To="Reference"
      Matrix="
        1 0 0 0
        0 1 0 0
        0 0 1 0
        0 0 0 1" />
  </CoordinateDefinitions>

  <PlusOpenIGTLinkServer
    MaxNumberOfIgtlMessagesToSend="1"
    MaxTimeSpentWithProcessingMs="50"
    ListeningPort="18944"
    SendValidTransformsOnly="true"
    OutputChannelId="TrackedVideoStream">
    <DefaultClientInfo>
      <MessageTypes>
        <Message Type="IMAGE" />
        <Message Type="TRANSFORM" />
      </MessageTypes>
      <TransformNames>
        <Transform Name="NeedleToTracker" />
        <Transform Name="StylusToTracker" />
        <Transform Name="ReferenceToTracker" />
      </TransformNames>
      <ImageNames>
        <Image Name="Image" EmbeddedTransformToFrame="Reference" />
      </ImageNames>
    </DefaultClientInfo>
  </PlusOpenIGTLinkServer>
</PlusConfiguration>
