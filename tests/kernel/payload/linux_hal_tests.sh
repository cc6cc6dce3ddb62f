# Kernel test: tests/linux (mwd_linux_tests) against the VM's real vcan0 and gpio-sim chip.
. ./lib.sh
MWD_TEST_CAN_MAX_SEND_NS=200000000 MWD_TEST_CAN_IFACE=vcan0 MWD_TEST_GPIOCHIP_LABEL=$MWD_GPIO_SIM_LABEL ./mwd_linux_tests > /tmp/t.out 2>&1; rc=$?
cat /tmp/t.out
check "mwd_linux_tests with MWD_TEST_CAN_IFACE=vcan0 MWD_TEST_GPIOCHIP_LABEL=mwd-sim" [ "$rc" -eq 0 ]
check "no test skipped" [ "$(grep -c '\[  SKIPPED \]' /tmp/t.out)" = 0 ]
finish
