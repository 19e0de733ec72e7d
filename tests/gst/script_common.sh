# Sourced by the shell tests of this directory (playback.sh, stored.sh):
# fail WHY records a failure in $status and shows the end of out.txt, where
# each step leaves what the tool it ran printed.
fail () {
  echo "FAIL: $1"
  [ -f out.txt ] && sed 's/^/    /' out.txt | tail -20
  status=1
}
