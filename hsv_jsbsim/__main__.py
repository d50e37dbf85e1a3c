import sys

from hsv_jsbsim.cli import main

sys.exit(main())
