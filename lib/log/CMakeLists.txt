# module log
