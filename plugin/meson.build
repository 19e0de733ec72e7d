gst_dep = dependency('gstreamer-1.0', version : '>= 1.20', required : get_option('plugin'))
gstbase_dep = dependency('gstreamer-base-1.0', version : '>= 1.20', required : get_option('plugin'))
gstvideo_dep = dependency('gstreamer-video-1.0', version : '>= 1.20', required : get_option('plugin'))
gstrtp_dep = dependency('gstreamer-rtp-1.0', version : '>= 1.20', required : get_option('plugin'))
osmesa_dep = dependency('osmesa', required : get_option('renderer'))

have_plugin = gst_dep.found() and gstbase_dep.found()
have_rtp_elements = false
if have_plugin
  plugin_sources = files(
    'gstmeshwaveplugin.c',
    'gstmeshcommon.c',
    'gstmeshtestsrc.c',
    'gstmeshcacheparse.c',
    'gstobjparse.c',
    'gstmeshcacheenc.c',
  )
  plugin_c_args = ['-DPACKAGE_VERSION="@0@"'.format(meson.project_version()),
                   '-DGST_PACKAGE_NAME="meshwave"', '-DGST_PACKAGE_ORIGIN="meshwave"',
                   '-DPACKAGE="meshwave"']
  plugin_deps = [meshwave_dep, gst_dep, gstbase_dep]
  if get_option('codec_elements')
    plugin_sources += files('gstmeshwaveenc.c', 'gstmeshwavedec.c', 'gstmeshwaveparse.c')
    plugin_c_args += ['-DHAVE_MESHWAVE_CODEC_ELEMENTS']
    # rtpmeshwavepay / rtpmeshwavedepay (doc/rtp.md); force-key-unit events
    # come from gstreamer-video.
    have_rtp_elements = gstrtp_dep.found() and gstvideo_dep.found()
    if have_rtp_elements
      plugin_sources += files('gstrtpmeshwavepay.c', 'gstrtpmeshwavedepay.c',
                              'gstrtpmeshwavepayload.c')
      plugin_c_args += ['-DHAVE_MESHWAVE_RTP']
      plugin_deps += [gstrtp_dep, gstvideo_dep]
    endif
  endif
  have_renderer = osmesa_dep.found() and gstvideo_dep.found()
  if have_renderer
    plugin_sources += files('gstmeshrender.c')
    if get_option('codec_elements')
      plugin_sources += files('gstmeshwavevideodec.c')
    endif
    plugin_c_args += ['-DHAVE_MESHRENDER']
    plugin_deps += [osmesa_dep, gstvideo_dep, libm]
  endif
  gstmeshwave = library('gstmeshwave', plugin_sources,
    c_args : plugin_c_args,
    dependencies : plugin_deps,
    install : true,
    install_dir : get_option('libdir') / 'gstreamer-1.0')
  plugin_dir = meson.current_build_dir()
endif
