param speed = 10 mms
