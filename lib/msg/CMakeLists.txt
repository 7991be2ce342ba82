# module msg
