# The dashboard's browser test: headless Chromium (Debian `chromium`) driven over the
# DevTools protocol by dashboard_test.mjs (Node 20, no npm packages), against the built
# gwrl binary. Screenshots of every page land in build/tests/e2e/screenshots/.
find_program(GWRL_NODE node)
find_program(GWRL_CHROMIUM chromium)
if(GWRL_NODE AND GWRL_CHROMIUM)
  add_test(NAME e2e_dashboard
           COMMAND ${GWRL_NODE} --experimental-websocket ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_test.mjs
                   $<TARGET_FILE:gwrl> ${CMAKE_CURRENT_BINARY_DIR}/screenshots)
  set_tests_properties(e2e_dashboard PROPERTIES TIMEOUT 480 LABELS e2e
                       ENVIRONMENT "CHROMIUM=${GWRL_CHROMIUM}")
else()
  message(WARNING "the browser test needs node (Debian nodejs) and chromium; it will fail")
  add_test(NAME e2e_dashboard COMMAND ${CMAKE_COMMAND} -E echo "e2e_dashboard needs nodejs and chromium installed")
  set_tests_properties(e2e_dashboard PROPERTIES WILL_FAIL FALSE PASS_REGULAR_EXPRESSION "^$")
endif()
