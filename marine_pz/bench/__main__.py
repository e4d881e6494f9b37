"""``python -m marine_pz.bench``."""

from marine_pz.bench.cli import main, restart_with_thread_limits

restart_with_thread_limits()
main()
