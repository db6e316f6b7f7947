<PlusConfiguration version="2.3">
  <!--
    MTFluoroNav in the room (Docs/OpenIGTLink.md): the C-arm monitor grabbed by an Epiphan
    frame grabber, the tools tracked by an NDI Aurora, both mixed into one stream and sent by
    PlusServer's OpenIGTLink server on port 18944 under the names the engine expects:
      Image_Reference      the grabbed monitor (IMAGE, 8-bit grey)
      NeedleToTracker      T_Needle^Tracker (TRANSFORM)
      StylusToTracker      T_Stylus^Tracker, for the pyramid and pivot calibrations
      ReferenceToTracker   the reference sensor on the mounting frame: its motion between
                           shots flags frame_or_patient_moved
    A header-version-2 client (mtfn igtl-receive, Slicer) also gets each tool's
    TransformStatus; with SendValidTransformsOnly a version-1 client just sees a missing tool
    stop updating.
    Adjust SerialPort (Aurora's COM port or /dev/ttyUSB index), the Aurora PortName of each
    sensor, and ClipRectangleOrigin/Size to the monitor's fluoro region (or leave the clip
    out: the engine crops the fluoro region itself).
  -->
  <DataCollection StartupDelaySec="1.0">
    <DeviceSet
      Name="MTFluoroNav: Epiphan C-arm monitor + NDI Aurora"
      Description="Grabbed C-arm monitor and Aurora tools, mixed and broadcast over OpenIGTLink for MTFluoroNav" />

    <Device
      Id="TrackerDevice"
      Type="AuroraTracker"
      SerialPort="1"
      BaudRate="115200"
      AcquisitionRate="40"
      LocalTimeOffsetSec="0.0"
      ToolReferenceFrame="Tracker">
      <DataSources>
        <DataSource Type="Tool" Id="Needle" PortName="0" />
        <DataSource Type="Tool" Id="Stylus" PortName="1" />
        <DataSource Type="Tool" Id="Reference" PortName="2" />
      </DataSources>
      <OutputChannels>
        <OutputChannel Id="TrackerStream">
          <DataSource Id="Needle" />
          <DataSource Id="Stylus" />
          <DataSource Id="Reference" />
        </OutputChannel>
      </OutputChannels>
    </Device>

    <Device
      Id="VideoDevice"
      Type="Epiphan"
      AcquisitionRate="30"
      LocalTimeOffsetSec="0.0">
      <DataSources>
        <!-- Grey (BRIGHTNESS): a third of RGB's bandwidth; fluoroscopy has no colour. -->
        <DataSource Type="Video" Id="Video" PortUsImageOrientation="MF" ImageType="BRIGHTNESS" />
      </DataSources>
      <OutputChannels>
        <OutputChannel Id="VideoStream" VideoDataSourceId="Video" />
      </OutputChannels>
    </Device>

    <Device Id="TrackedVideoDevice" Type="VirtualMixer">
      <InputChannels>
        <InputChannel Id="TrackerStream" />
        <InputChannel Id="VideoStream" />
      </InputChannels>
      <OutputChannels>
        <OutputChannel Id="TrackedVideoStream" />
      </OutputChannels>
    </Device>

    <!-- Records the session as a Plus sequence file (mtfn serve replays it); start and stop it
         with Plus's StartRecording / StopRecording commands. -->
    <Device
      Id="CaptureDevice"
      Type="VirtualCapture"
      BaseFilename="MTFluoroNavSession.igs.mha"
      EnableFileCompression="TRUE"
      EnableCapturingOnStart="FALSE">
      <InputChannels>
        <InputChannel Id="TrackedVideoStream" />
      </InputChannels>
    </Device>
  </DataCollection>

  <CoordinateDefinitions>
    <!-- The grabbed monitor has no tracked pose: a fixed ImageToReference only makes Plus name
         the stream Image_Reference. The engine uses the pixels, never this matrix. -->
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
