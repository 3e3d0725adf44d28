"""Results over seeds: ``hrlnav sweep`` trains scenes x methods x seeds as Ray tasks
(``runner``) into one run folder per trial (``trial``, ``plan``), from a sweep file
(``spec``), printing its progress (``progress``); ``hrlnav sweep-report`` gives each
cell's mean and spread over seeds (``report``, ``stats``). Ray is imported only by the
runner, when a sweep runs: the rest works without it."""
